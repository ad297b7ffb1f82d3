"""Kick and drift of the leapfrog (central difference) scheme on the chain's nodes.

Positions x_n at t_n = n dt, velocities at half steps.  The elastic and contact forces are
explicit.  The bending damping force -C v is centred, -C (v_{n-1/2} + v_{n+1/2}) / 2, which
makes each step solve (J + dt/2 C) omega_{n+1/2} = rhs, a tridiagonal system in the node
rotations (factored once, solved from both ends: tridiag.py).  This is the classic central
difference method: stable for dt < 2/omega_max whatever the damping, where the lagged
(explicit) damping force would need dt smaller by (sqrt(1 + xi^2) - xi), about 1/20 at
N = 81 with beta = 4.1e-4 s.  ``centred_damping = False`` selects that lagged force, kept to
show that the centred one changes no result.

Kinetic energies are taken from the centred velocities v_n = (v_{n-1/2} + v_{n+1/2}) / 2.
"""
from collections import namedtuple

import numpy as np

from .jit import phase_njit
from .tridiag import twisted_factors, twisted_solve


#: The nodes' state and per-step work arrays (n_nodes each unless said).
Nodes = namedtuple("Nodes", (
    "w",          # displacement [m]
    "th",         # rotation [rad]
    "vw",         # dw/dt at the last half step, v_{n-1/2} [m/s]
    "vth",        # dtheta/dt at the last half step [rad/s]
    "vth_new",    # ... at the next half step, while it is solved for
    "vth_sync",   # centred, at t_n
    "vth_pad",    # omega_{n-1/2} of node i at i + 1, zero beyond the chain (n_nodes + 2)
    "th_rest",    # the stop rule's soft rest rotations
    "e_kin",      # each node's translational kinetic energy at t_n [J]
    "e_rot",      # its rotational one (zero where the rotation is held) [J]
    "rhs",        # the rotation solve's right-hand side and work array (n_free rotations)
    "y_tri",
    "ends",       # the supported end nodes: the left end, and the right one (int, 2)
    "v_old_ends",  # their v_{n-1/2} [m/s] (2)
    "fd_ends",    # their dashpot force at t_n [N] (2)
))


def new_nodes(nn: int, nr: int) -> Nodes:
    """A chain of ``nn`` nodes, ``nr`` of them with a free rotation, at rest (numpy)."""
    return Nodes(np.zeros(nn), np.zeros(nn), np.zeros(nn), np.zeros(nn), np.zeros(nn),
                 np.zeros(nn), np.zeros(nn + 2), np.zeros(nn), np.zeros(nn), np.zeros(nn),
                 np.zeros(nr), np.zeros(nr), np.array([0, nn - 1]), np.zeros(2), np.zeros(2))


@phase_njit
def rotation_system(J, cd, kb, nr, h, centred, implicit_bending):
    """The constant tridiagonal on the ``nr`` free rotations, factored once.

    Each connection a couples its two rotations through the relative rotation rate
    r = omega_{a+1} - omega_a.  The centred damping moment c_d (r_{n-1/2} + r_{n+1/2}) / 2
    puts h/2 c_d on the matrix (J + h/2 C) and on the right-hand side.  With
    ``implicit_bending`` the bending moment M_n of the kick becomes the average-acceleration
    (trapezoidal) moment (M_{n+1} + 2 M_n + M_{n-1}) / 4 on the slope k_b (``kb``, each
    connection's stiffest, so the matrix stays constant and the step stable whatever
    branch the law is on): M_n + k_b h / 4 (r_{n+1/2} - r_{n-1/2}), which adds h^2/4 k_b to
    the matrix and takes it off the right-hand side.  The added term is second order in h
    (k_b h^2/4 times the rotation's acceleration), the same as the scheme's own error.

    Returns (hc_pad, hr_pad, hb_pad, tri, tri_lo, tri_hi): the matrix's and the right-hand
    side's coefficient of connection a at a + 1 (zero beyond the chain; the same array
    when the bending is explicit), h^2/8 k_b the same way (the energy the implicit term
    holds: ``implicit_bending_energy``), and the twisted factors with their two middle
    off-diagonal entries (all zeros with the lagged damping, which solves nothing)."""
    na = cd.shape[0]
    hc_pad = np.zeros(na + 2)
    for a in range(na):
        hc_pad[a + 1] = 0.5 * h * cd[a]
    hr_pad = hc_pad
    hb_pad = np.zeros(na + 2)
    if implicit_bending:
        hr_pad = hc_pad.copy()
        for a in range(na):
            b = 0.25 * h * h * kb[a]
            hc_pad[a + 1] += b
            hr_pad[a + 1] -= b
            hb_pad[a + 1] = 0.5 * b
    if not centred:
        return hc_pad, hr_pad, hb_pad, np.zeros((3, 1)), 0.0, 0.0
    diag = np.zeros(nr)
    off = np.zeros(nr)
    for i in range(nr):
        diag[i] = J[i] + hc_pad[i] + hc_pad[i + 1]
        off[i] = -hc_pad[i + 1] if i < nr - 1 else 0.0
    tri = twisted_factors(diag, off)
    k_mid = nr // 2
    tri_lo = off[k_mid - 1] if k_mid > 0 else 0.0
    tri_hi = off[k_mid] if k_mid < nr - 1 else 0.0
    return hc_pad, hr_pad, hb_pad, tri, tri_lo, tri_hi


@phase_njit
def node_force(t_pad, i, ic, F_ic, F_icr):
    """The force [N] on node i's displacement: its two connections' shear forces and its
    share of the contact force (nodes ic and ic + 1 carry F_ic and F_icr)."""
    return (0.0 - t_pad[i]) + t_pad[i + 1] + (
        F_ic if i == ic else (F_icr if i == ic + 1 else 0.0))


@phase_njit
def kick_translations(vw, e_kin, t_pad, m, invm, h, F, xi, ic):
    """v_{n-1/2} -> v_{n+1/2} of every node's displacement under the shear forces and the
    contact force, shared by nodes ic and ic + 1 as (1 - xi) F and xi F (the hat functions
    the block sees w through); each node's kinetic energy at t_n into ``e_kin`` (SIMD).
    Held nodes have 1/m = 0; the supported ends are kicked again by supports.kick_ends."""
    F_ic = (1.0 - xi) * F
    F_icr = xi * F
    for i in range(vw.shape[0]):
        f_i = node_force(t_pad, i, ic, F_ic, F_icr)
        v_old = vw[i]
        v_new = v_old + h * f_i * invm[i]
        vs = 0.5 * (v_old + v_new)
        e_kin[i] = 0.5 * m[i] * vs * vs
        vw[i] = v_new


@phase_njit
def kick_rotations_centred(vth_pad, vth_new, mi_pad, mj_pad, J, hr_pad, tri, tri_lo, tri_hi,
                           rhs, y_tri, h, nr):
    """omega_{n-1/2} -> omega_{n+1/2} of the ``nr`` free rotations into ``vth_new`` under
    the connections' end moments and the centred bending damping (and, with implicit
    bending, its trapezoidal term): the tridiagonal solve (``rotation_system``)."""
    for i in range(nr):
        fth_i = mj_pad[i] + mi_pad[i + 1]
        v0 = vth_pad[i + 1]
        r = J[i] * v0 + h * fth_i
        r += hr_pad[i + 1] * (vth_pad[i + 2] - v0)
        r -= hr_pad[i] * (v0 - vth_pad[i])
        rhs[i] = r
    twisted_solve(tri, tri_lo, tri_hi, rhs, y_tri, vth_new)


@phase_njit
def kick_rotations_lagged(vth, vth_new, mi_pad, mj_pad, J, cd, h, nr):
    """The same with the lagged (explicit) damping force."""
    na = cd.shape[0]
    for i in range(nr):
        fth_i = mj_pad[i] + mi_pad[i + 1]
        fd = 0.0
        if i < na:
            fd += cd[i] * (vth[i + 1] - vth[i])
        if i > 0:
            fd -= cd[i - 1] * (vth[i] - vth[i - 1])
        vth_new[i] = vth[i] + h * (fth_i + fd) / J[i]


@phase_njit
def implicit_bending_energy(vth_pad, hb_pad):
    """The energy [J] the implicit bending term holds after the kick: its moments did the
    work -sum_a h^2/8 k_b (r_{n+1/2}^2 - r_{n-1/2}^2) on the rotations, a sum that
    telescopes to this (the loop counts it in the stem's kinetic energy)."""
    e = 0.0
    for a in range(hb_pad.shape[0] - 2):
        r = vth_pad[a + 2] - vth_pad[a + 1]
        e += hb_pad[a + 1] * r * r
    return e


@phase_njit
def commit_rotations(vth, vth_new, vth_pad, vth_sync, e_rot, J, nr):
    """omega_{n+1/2} becomes the state; the centred rotation velocities at t_n into
    ``vth_sync`` and each node's rotational kinetic energy into ``e_rot``."""
    for i in range(nr):
        vs = 0.5 * (vth[i] + vth_new[i])
        vth_sync[i] = vs
        e_rot[i] = 0.5 * J[i] * vs * vs
        vth[i] = vth_new[i]
        vth_pad[i + 1] = vth_new[i]


@phase_njit
def drift(w, th, vw, vth, h, nr):
    """x_{n+1} = x_n + h v_{n+1/2} for the chain's displacements and free rotations."""
    for i in range(w.shape[0]):
        w[i] += h * vw[i]
    for i in range(nr):
        th[i] += h * vth[i]
