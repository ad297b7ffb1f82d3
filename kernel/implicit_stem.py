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
recurrences (y_i = S_i^-1 b_i - E_i y_{i-1}, then x_i = y_i - G_i x_{i+1}) from both ends
towards the middle node at once (``twisted_block_factors``), with the factors
precomputed: each step of a recurrence is one 2x2 multiply on the last node's two values,
kept in registers (a chain of a multiply and two adds per node, not per dof).
Held dofs (the pinned ends' w, the half model's mid-span rotation) have an identity row
and column, and a zero right-hand side.

Energy: the implicit term's forces do the work -h^2/8 (u_{n+1/2}'K u_{n+1/2} -
u_{n-1/2}'K u_{n-1/2}) over a step, which telescopes: the energy it holds after the kick,
h^2/8 u_{n+1/2}'K u_{n+1/2} (``held_energy``), is the kinetic energy of M + h^2/4 K less
that of M, and the loop counts it in the stem's kinetic energy (integrate.py).
"""
import numpy as np

from .jit import kernel_njit, phase_njit
from .motion import commit_rotations, node_force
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
    fac = twisted_block_factors(band, nn)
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


@kernel_njit
def _coupling(band, i):
    """A[node i, node i+1] as (c00, c01, c10, c11) (rows w_i, th_i; columns w_i+1, th_i+1)."""
    return band[2 * i + 2, 2], band[2 * i + 3, 3], band[2 * i + 2, 1], band[2 * i + 3, 2]


@kernel_njit
def _schur(d00, d01, d11, p00, p01, p11, c00, c01, c10, c11):
    """D - C' P C for the symmetric D, P (P an inverse pivot) and the coupling C (2x2)."""
    q00 = p00 * c00 + p01 * c10
    q01 = p00 * c01 + p01 * c11
    q10 = p01 * c00 + p11 * c10
    q11 = p01 * c01 + p11 * c11
    return (d00 - (c00 * q00 + c10 * q10), d01 - (c00 * q01 + c10 * q11),
            d11 - (c01 * q01 + c11 * q11))


@kernel_njit
def twisted_block_factors(band, nn):
    """Factors (N_FACTORS, nn) of the block-tridiagonal matrix ``band`` (band[r, k] =
    A[r, r - k]) eliminated from both ends towards the middle node k = nn // 2, so that the
    solve runs two recurrences of half the length at once (the same exact solution,
    rounded differently; tridiag.py does the same for the scalar system).

    Top nodes i < k: rows 0-3 S_i^-1 (S_i = D_i - B' S_{i-1}^-1 B, B = A[i-1, i]), 4-7
    E_i = S_i^-1 B', 8-11 G_i = S_i^-1 A[i, i+1].  Bottom nodes i > k, from the far end:
    0-3 T_i^-1 (T_i = D_i - C T_{i+1}^-1 C', C = A[i, i+1]), 4-7 F_i = T_i^-1 C, 8-11 H_i =
    T_i^-1 A[i-1, i]'.  Middle node: 0-3 the inverse of D_k less both sides' Schur terms,
    4-7 A[k-1, k]', 8-11 A[k, k+1]."""
    fac = np.zeros((N_FACTORS, nn))
    k = nn // 2
    # top, downwards
    p00 = p01 = p11 = 0.0
    for i in range(k + 1):
        d00 = band[2 * i, 0]
        d01 = band[2 * i + 1, 1]
        d11 = band[2 * i + 1, 0]
        b00 = b01 = b10 = b11 = 0.0
        if i > 0:
            b00, b01, b10, b11 = _coupling(band, i - 1)
            d00, d01, d11 = _schur(d00, d01, d11, p00, p01, p11, b00, b01, b10, b11)
        if i == k:
            fac[4, k], fac[5, k], fac[6, k], fac[7, k] = b00, b10, b01, b11     # B'
            mid = (d00, d01, d11)
            break
        det = d00 * d11 - d01 * d01
        p00, p01, p11 = d11 / det, -d01 / det, d00 / det
        fac[0, i], fac[1, i], fac[2, i], fac[3, i] = p00, p01, p01, p11
        fac[4, i] = p00 * b00 + p01 * b01              # E_i = S_i^-1 B'
        fac[5, i] = p00 * b10 + p01 * b11
        fac[6, i] = p01 * b00 + p11 * b01
        fac[7, i] = p01 * b10 + p11 * b11
        c00, c01, c10, c11 = _coupling(band, i)        # G_i = S_i^-1 A[i, i+1]
        fac[8, i] = p00 * c00 + p01 * c10
        fac[9, i] = p00 * c01 + p01 * c11
        fac[10, i] = p01 * c00 + p11 * c10
        fac[11, i] = p01 * c01 + p11 * c11
    # bottom, upwards
    p00 = p01 = p11 = 0.0
    d00, d01, d11 = mid
    for i in range(nn - 1, k - 1, -1):
        e00 = band[2 * i, 0]
        e01 = band[2 * i + 1, 1]
        e11 = band[2 * i + 1, 0]
        c00 = c01 = c10 = c11 = 0.0
        if i < nn - 1:
            c00, c01, c10, c11 = _coupling(band, i)
            # D - C P C': the Schur term of the coupling's transpose
            e00, e01, e11 = _schur(e00, e01, e11, p00, p01, p11, c00, c10, c01, c11)
        if i == k:
            d00 += e00 - band[2 * k, 0]                  # D_k less both Schur terms
            d01 += e01 - band[2 * k + 1, 1]
            d11 += e11 - band[2 * k + 1, 0]
            fac[8, k], fac[9, k], fac[10, k], fac[11, k] = c00, c01, c10, c11   # C
            break
        det = e00 * e11 - e01 * e01
        p00, p01, p11 = e11 / det, -e01 / det, e00 / det
        fac[0, i], fac[1, i], fac[2, i], fac[3, i] = p00, p01, p01, p11
        fac[4, i] = p00 * c00 + p01 * c10              # F_i = T_i^-1 C
        fac[5, i] = p00 * c01 + p01 * c11
        fac[6, i] = p01 * c00 + p11 * c10
        fac[7, i] = p01 * c01 + p11 * c11
        if i > 0:                                      # H_i = T_i^-1 A[i-1, i]'
            b00, b01, b10, b11 = _coupling(band, i - 1)
            fac[8, i] = p00 * b00 + p01 * b01
            fac[9, i] = p00 * b10 + p01 * b11
            fac[10, i] = p01 * b00 + p11 * b01
            fac[11, i] = p01 * b10 + p11 * b11
    det = d00 * d11 - d01 * d01
    fac[0, k], fac[1, k], fac[2, k], fac[3, k] = d11 / det, -d01 / det, -d01 / det, d00 / det
    return fac


@phase_njit
def _eliminate(fac, u, i, p0, p1):
    """Node i's step of an elimination: S^-1 b_i - E_i (p0, p1), written into u and
    returned (the next node's previous values)."""
    r0 = u[3 + 2 * i]
    r1 = u[4 + 2 * i]
    n0 = (fac[0, i] * r0 + fac[1, i] * r1) - (fac[4, i] * p0 + fac[5, i] * p1)
    n1 = (fac[2, i] * r0 + fac[3, i] * r1) - (fac[6, i] * p0 + fac[7, i] * p1)
    u[3 + 2 * i] = n0
    u[4 + 2 * i] = n1
    return n0, n1


@phase_njit
def _substitute(fac, u, i, p0, p1):
    """Node i's step of a back substitution: y_i - G_i (p0, p1), written into u and
    returned."""
    n0 = u[3 + 2 * i] - (fac[8, i] * p0 + fac[9, i] * p1)
    n1 = u[4 + 2 * i] - (fac[10, i] * p0 + fac[11, i] * p1)
    u[3 + 2 * i] = n0
    u[4 + 2 * i] = n1
    return n0, n1


@phase_njit
def block_solve(fac, u, nn):
    """Solve the step's system for the right-hand side in ``u[3 : 3 + 2 nn]`` (node i's w,
    theta at 3 + 2i, 4 + 2i), in place, from both ends at once (twisted_block_factors):
    the two recurrences interleaved in one loop so that their latencies overlap, each
    step one 2x2 multiply on the last node's two values, kept in registers."""
    k = nn // 2
    nb = nn - 1 - k                          # bottom nodes; the top has k >= nb
    t0 = t1 = b0 = b1 = 0.0
    for j in range(k):
        t0, t1 = _eliminate(fac, u, j, t0, t1)
        if j < nb:
            b0, b1 = _eliminate(fac, u, nn - 1 - j, b0, b1)
    r0 = u[3 + 2 * k] - (fac[4, k] * t0 + fac[5, k] * t1) - (fac[8, k] * b0 + fac[9, k] * b1)
    r1 = u[4 + 2 * k] - (fac[6, k] * t0 + fac[7, k] * t1) - (fac[10, k] * b0 + fac[11, k] * b1)
    x0 = fac[0, k] * r0 + fac[1, k] * r1
    x1 = fac[2, k] * r0 + fac[3, k] * r1
    u[3 + 2 * k] = x0
    u[4 + 2 * k] = x1
    t0 = b0 = x0
    t1 = b1 = x1
    for j in range(1, k + 1):
        t0, t1 = _substitute(fac, u, k - j, t0, t1)
        if j <= nb:
            b0, b1 = _substitute(fac, u, k + j, b0, b1)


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
        f_i = node_force(t_pad, i, ic, F_ic, F_icr)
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
    commit_rotations(vth, u[4:4 + 2 * nr:2], vth_pad, vth_sync, e_rot, J, nr)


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

