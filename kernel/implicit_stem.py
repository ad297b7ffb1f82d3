"""``stepping = implicit``: the stem's shear and bending on the average-acceleration rule.

The kick of every node's translation and rotation becomes one linear solve,

    (M + h/2 C + h^2/4 K) u_{n+1/2} = (M + h^2/4 K - h/2 C) u_{n-1/2} + h f_n,

for u = (v_0, omega_0, v_1, omega_1, ...), where f_n are the forces of the explicit
scheme at x_n (the bending law's moments, the shear forces, the contact, the supports'
elastic force), C the centred bending damping (and the supports' dashpots) and K the chain's
stiffness: shear k_s and bending at each connection's stiffest slope k_b
(bending.stiffest_slopes).  That is the force of the explicit step with K x_n replaced by
K (x_{n+1} + 2 x_n + x_{n-1}) / 4, a change of second order in h (h^2/4 K times the
acceleration), as the scheme's own error.  With K constant the matrix is constant for a
case and factored once.  The scheme is stable while h^2 x'K_e x < 4 x'M x for the part
K_e still explicit (the contact spring and the supports' springs), whatever the stem's
stiffness, as long as the bending law's tangent never exceeds k_b (scene.py sets the step).

The matrix is block tridiagonal in 2x2 node blocks.  The solve runs the block Thomas
recurrences, y_i = S_i^-1 b_i - E_i y_{i-1} down and x_i = y_i - G_i x_{i+1} back up, with
the factors precomputed: each step of a recurrence is one 2x2 multiply on the last node's
two values, kept in registers (a chain of a multiply and two adds per node, not per dof).
Held dofs (the pinned ends' w, the half model's mid-span rotation) have an identity row
and column, and a zero right-hand side.

Energy: the implicit term's forces do the work -h^2/8 (u_{n+1/2}'K u_{n+1/2} -
u_{n-1/2}'K u_{n-1/2}) over a step, which telescopes: the energy it holds after the kick,
h^2/8 u_{n+1/2}'K u_{n+1/2}, joins the internal side of the balance (``kick_stem``).
"""
import numpy as np

from .jit import kernel_njit, phase_njit
from .supports import support_elastic

#: rows of the factors (``stem_system``), per node: S^-1 (00, 01, 10, 11), E (4), G (4)
N_FACTORS = 12


@kernel_njit
def stem_system(m, J, invm, l, ks, kb, cd, h, nr, ends, n_ends, c_support):
    """The factors of the step's matrix and the per-connection coefficients.

    ``m``, ``J``, ``invm`` the nodes' masses [kg], rotary inertias [kg m2] and 1/m (0:
    w held); ``l``, ``ks``, ``kb``, ``cd`` per connection; ``h`` the step [s]; rotations
    0 .. nr-1 free; the supported end nodes ``ends[:n_ends]`` with dashpots ``c_support``
    [N s/m].  Returns (factors (N_FACTORS, n_nodes), mask (2 n_nodes: 0 on held dofs),
    a_s = h^2/4 k_s, a_b = h^2/4 k_b - h/2 c_d (padded: connection a at a + 1),
    e_s = h^2/8 k_s, e_b = h^2/8 k_b)."""
    nn = m.shape[0]
    n2 = 2 * nn
    na = l.shape[0]
    band = np.zeros((n2, 4))           # band[r, k] = A[r, r - k]
    for i in range(nn):
        band[2 * i, 0] += m[i]
        band[2 * i + 1, 0] += J[i]
    for e in range(n_ends):
        band[2 * ends[e], 0] += 0.5 * h * c_support
    g = np.zeros(4)
    hv = np.array([0.0, -1.0, 0.0, 1.0])
    for a in range(na):
        # shear k_s g g' with g = (-1, -l/2, 1, -l/2), bending (k_b + 2 c_d / h) hv hv'
        cs = 0.25 * h * h * ks[a]
        cb = 0.25 * h * h * kb[a] + 0.5 * h * cd[a]
        g[0] = -1.0
        g[1] = -0.5 * l[a]
        g[2] = 1.0
        g[3] = -0.5 * l[a]
        for r in range(4):
            for c in range(r + 1):
                band[2 * a + r, r - c] += cs * g[r] * g[c] + cb * hv[r] * hv[c]
    mask = np.ones(n2)
    for i in range(nn):
        if invm[i] == 0.0:
            mask[2 * i] = 0.0
        if i >= nr:
            mask[2 * i + 1] = 0.0
    for r in range(n2):
        if mask[r] == 0.0:
            band[r, 0] = 1.0
            for k in range(1, 4):
                band[r, k] = 0.0
                if r + k < n2:
                    band[r + k, k] = 0.0
    fac = np.zeros((N_FACTORS, nn))
    p00 = 0.0                          # S_{i-1}^-1 (symmetric)
    p01 = 0.0
    p11 = 0.0
    b00 = b01 = b10 = b11 = 0.0
    for i in range(nn):
        d00 = band[2 * i, 0]
        d01 = band[2 * i + 1, 1]
        d11 = band[2 * i + 1, 0]
        if i > 0:
            # B = A[node i-1, node i] (rows w_{i-1}, th_{i-1}; columns w_i, th_i)
            b00 = band[2 * i, 2]
            b10 = band[2 * i, 1]
            b01 = band[2 * i + 1, 3]
            b11 = band[2 * i + 1, 2]
            q00 = p00 * b00 + p01 * b10      # Q = S_{i-1}^-1 B
            q01 = p00 * b01 + p01 * b11
            q10 = p01 * b00 + p11 * b10
            q11 = p01 * b01 + p11 * b11
            d00 -= b00 * q00 + b10 * q10     # S_i = D_i - B' Q
            d01 -= b00 * q01 + b10 * q11
            d11 -= b01 * q01 + b11 * q11
        det = d00 * d11 - d01 * d01
        i00 = d11 / det
        i01 = -d01 / det
        i11 = d00 / det
        fac[0, i] = i00
        fac[1, i] = i01
        fac[2, i] = i01
        fac[3, i] = i11
        if i > 0:                            # E_i = S_i^-1 B'
            fac[4, i] = i00 * b00 + i01 * b01
            fac[5, i] = i00 * b10 + i01 * b11
            fac[6, i] = i01 * b00 + i11 * b01
            fac[7, i] = i01 * b10 + i11 * b11
        if i < nn - 1:                       # G_i = S_i^-1 A[node i, node i+1]
            c00 = band[2 * i + 2, 2]
            c10 = band[2 * i + 2, 1]
            c01 = band[2 * i + 3, 3]
            c11 = band[2 * i + 3, 2]
            fac[8, i] = i00 * c00 + i01 * c10
            fac[9, i] = i00 * c01 + i01 * c11
            fac[10, i] = i01 * c00 + i11 * c10
            fac[11, i] = i01 * c01 + i11 * c11
        p00 = i00
        p01 = i01
        p11 = i11
    a_s = np.zeros(na + 2)
    a_b = np.zeros(na + 2)
    e_s = np.zeros(na)
    e_b = np.zeros(na)
    for a in range(na):
        a_s[a + 1] = 0.25 * h * h * ks[a]
        a_b[a + 1] = 0.25 * h * h * kb[a] - 0.5 * h * cd[a]
        e_s[a] = 0.125 * h * h * ks[a]
        e_b[a] = 0.125 * h * h * kb[a]
    return fac, mask, a_s, a_b, e_s, e_b


@phase_njit
def block_solve(fac, u, nn):
    """Solve the step's system for the right-hand side in ``u[3 : 3 + 2 nn]`` (node i's w,
    theta at 3 + 2i, 4 + 2i), in place."""
    y0 = 0.0
    y1 = 0.0
    for i in range(nn):
        b0 = u[3 + 2 * i]
        b1 = u[4 + 2 * i]
        n0 = (fac[0, i] * b0 + fac[1, i] * b1) - (fac[4, i] * y0 + fac[5, i] * y1)
        n1 = (fac[2, i] * b0 + fac[3, i] * b1) - (fac[6, i] * y0 + fac[7, i] * y1)
        u[3 + 2 * i] = n0
        u[4 + 2 * i] = n1
        y0 = n0
        y1 = n1
    x0 = 0.0
    x1 = 0.0
    for j in range(nn):
        i = nn - 1 - j
        n0 = u[3 + 2 * i] - (fac[8, i] * x0 + fac[9, i] * x1)
        n1 = u[4 + 2 * i] - (fac[10, i] * x0 + fac[11, i] * x1)
        u[3 + 2 * i] = n0
        u[4 + 2 * i] = n1
        x0 = n0
        x1 = n1


@phase_njit
def stem_rhs(vw, vth, t_pad, mi_pad, mj_pad, m, J, l, mask, a_s, a_b, u, cs, cp, cq, h, F,
             xi, ic):
    """The step's right-hand side into ``u[3 : 3 + 2 n_nodes]``: (M + h^2/4 K - h/2 C)
    u_{n-1/2} + h f_n without the supports (``ends_rhs``); ``cs``, ``cp``, ``cq`` (n_conn +
    2, padded) are work arrays: each connection's share on its nodes."""
    nn = vw.shape[0]
    na = l.shape[0]
    for a in range(na):
        sd = vw[a + 1] - vw[a] - 0.5 * l[a] * (vth[a] + vth[a + 1])
        rb = a_b[a + 1] * (vth[a + 1] - vth[a])
        c_s = a_s[a + 1] * sd
        cs[a + 1] = c_s
        cp[a + 1] = 0.5 * l[a] * c_s + rb
        cq[a + 1] = rb - 0.5 * l[a] * c_s
    F_ic = (1.0 - xi) * F
    F_icr = xi * F
    for i in range(nn):
        f_i = (0.0 - t_pad[i]) + t_pad[i + 1] + (
            F_ic if i == ic else (F_icr if i == ic + 1 else 0.0))
        u[3 + 2 * i] = (m[i] * vw[i] + h * f_i + cs[i] - cs[i + 1]) * mask[2 * i]
        u[4 + 2 * i] = (J[i] * vth[i] + h * (mj_pad[i] + mi_pad[i + 1]) + cq[i]
                        - cp[i + 1]) * mask[2 * i + 1]


@phase_njit
def ends_rhs(w, vw, u, ends, n_ends, kind, k_sup, c_sup, s_sup, h):
    """The supported ends' elastic force (explicit) and dashpot (centred: its other half
    is in the matrix) on the right-hand side; returns the energy stored in them [J]."""
    E_stored = 0.0
    for e in range(n_ends):
        i = ends[e]
        f_el, e_el = support_elastic(w[i], kind, k_sup, s_sup)
        u[3 + 2 * i] += h * f_el - 0.5 * h * c_sup * vw[i]
        E_stored += e_el
    return E_stored


@phase_njit
def ends_dashpot(vw, u, ends, n_ends, c_sup, h, fd_ends, W_dashpot):
    """The dashpots' work over the last step (as supports.kick_ends), from v_{n-1/2} in
    ``vw`` and v_{n+1/2} in ``u``; returns the dissipated energy so far [J]."""
    for e in range(n_ends):
        i = ends[e]
        v_old = vw[i]
        fd = c_sup * 0.5 * (v_old + u[3 + 2 * i])
        W_dashpot += 0.5 * (fd_ends[e] + fd) * h * v_old
        fd_ends[e] = fd
    return W_dashpot


@phase_njit
def stem_commit(vw, vth, vth_pad, vth_sync, e_kin, e_rot, m, J, u, nr):
    """The solved velocities become the state; the centred ones' kinetic energies."""
    for i in range(vw.shape[0]):
        v_new = u[3 + 2 * i]
        vs = 0.5 * (vw[i] + v_new)
        e_kin[i] = 0.5 * m[i] * vs * vs
        vw[i] = v_new
    for i in range(nr):
        om = u[4 + 2 * i]
        vs = 0.5 * (vth[i] + om)
        vth_sync[i] = vs
        e_rot[i] = 0.5 * J[i] * vs * vs
        vth[i] = om
        vth_pad[i + 1] = om


@phase_njit
def held_energy(vw, vth, l, e_s, e_b):
    """The energy [J] the implicit term holds after the kick, h^2/8 u'K u (module
    docstring)."""
    e = 0.0
    for a in range(l.shape[0]):
        sd = vw[a + 1] - vw[a] - 0.5 * l[a] * (vth[a] + vth[a + 1])
        r = vth[a + 1] - vth[a]
        e += e_s[a] * sd * sd + e_b[a] * r * r
    return e

