"""The connections' phase of a step: the bending law and the shear on every connection
(docs/model.md section 3 (the bending law)), and the end forces they put on the nodes.

Each connection a joins nodes a and a + 1.  Its rotation phi = theta_{a+1} - theta_a
drives the multilinear bending law (bending.py); its shear strain
s = w_{a+1} - w_a - l (theta_a + theta_{a+1}) / 2 the elastic shear force T = k_s s.

Speed (benchmarks/kernel_profile.py): at N = 81 a step is a few hundred floating-point
operations on data that sit in L1, so what costs is dependency chains and branches, not
memory.  Both functions are loops without branches or running sums, which the compiler runs
in SIMD lanes; the exact bending law runs only on steps where some connection leaves the
envelope of its present branch (counted in the trial loop), and the largest-moment and
rupture tests only where some |M| can need them (counted here, tested in peaks.py).
"""
import math
from collections import namedtuple

import numpy as np

from . import layout as Y
from .bending import bending_step
from .jit import phase_njit

#: The connections' constant properties (rows of ``conn``, see layout.C_*), by name.
Props = namedtuple("Props", ("l", "ks", "ke", "knl", "ku", "me", "mr", "cd", "xc"))

#: The connections' state, carried from step to step (arrays of n_conn), and this step's
#: per-connection terms.  The loop takes the arrays out once, before its first step, and
#: hands the phases the arrays they use one by one: numba inlines the phases, and a tuple
#: of arrays handed to an inlined function counts a reference to every array in it at each
#: call, which cost as much as the step itself.  For the same reason each per-step phase is one
#: loop with no branch around it (the choice is the loop's caller's): numba then drops the
#: references it counts for the inlined call's arrays, which it cannot do across a branch.  ``t_pad``, ``mi_pad``, ``mj_pad`` hold the end forces padded with
#: a zero connection at each end (entry a + 1 for connection a), so that every node sums
#: (left connection) + (right connection) the same way (x + 0.0 == x).
Links = namedtuple("Links", (
    "phi_prev",   # rotation at the last step [rad]
    "dphi",       # this step's rotation increment [rad]
    "s_prev",     # shear strain at the last step [m]
    "M",          # bending moment [N m]
    "m_old",      # the moment before this step [N m]
    "md_prev",    # damping moment at the last step [N m]
    "pk_pos",     # envelope points reached on each side [N m] (bending.py)
    "pk_neg",
    "yielded",    # has the connection ever passed M_Elast
    "k_next",     # slope the next increment starts on: k_Elast until yielded, then k_Unld
    "env_pos",    # the envelope (infinite for elastic bending)
    "env_neg",
    "rupt_lim",   # |M| at which the rupture test must look (infinite for elastic bending)
    "t_pad",      # shear force T of connection a at a + 1 [N]
    "mi_pad",     # its end moment on node a:     l T / 2 + M [N m]
    "mj_pad",     # its end moment on node a + 1: l T / 2 - M [N m]
    "e_bend",     # this step's bending work of each connection [J]
    "e_shear",    # this step's shear work [J]
    "e_damp",     # this step's damping work [J]
))


@phase_njit
def props(conn):
    """``Props`` viewing the rows of ``conn`` (N_CONN_ROWS, n_conn)."""
    return Props(conn[Y.C_L], conn[Y.C_KS], conn[Y.C_KE], conn[Y.C_KNL], conn[Y.C_KU],
                 conn[Y.C_ME], conn[Y.C_MR], conn[Y.C_CD], conn[Y.C_X])


def new_links(conn, elastic: bool) -> Links:
    """The state of unloaded connections of ``conn`` (N_CONN_ROWS, n_conn): M = 0, both
    envelope points at M_Elast (numpy, made once per run; the envelope *is* the envelope
    points' arrays, unless the bending is elastic)."""
    na = conn.shape[1]
    pk_pos = conn[Y.C_ME].copy()
    pk_neg = conn[Y.C_ME].copy()
    inf = np.full(na, math.inf)
    return Links(np.zeros(na), np.zeros(na), np.zeros(na), np.zeros(na), np.zeros(na),
                 np.zeros(na), pk_pos, pk_neg, np.zeros(na, dtype=np.bool_),
                 conn[Y.C_KE].copy(), inf if elastic else pk_pos, inf if elastic else pk_neg,
                 inf.copy() if elastic else conn[Y.C_MR].copy(),
                 np.zeros(na + 2), np.zeros(na + 2), np.zeros(na + 2),
                 np.zeros(na), np.zeros(na), np.zeros(na))


@phase_njit
def bend_trial(th, phi_prev, dphi, M, m_old, k_next, env_pos, env_neg):
    """The bending law's trial step at x_n: the present branch's slope on every connection
    (no branch, SIMD).  Returns how many connections left their envelope: then the exact
    law (``bend_exact``) must run on them."""
    n_out = 0
    for a in range(M.shape[0]):
        phi = th[a + 1] - th[a]
        d = phi - phi_prev[a]
        phi_prev[a] = phi
        dphi[a] = d
        m0 = M[a]
        m_old[a] = m0
        trial = m0 + k_next[a] * d
        M[a] = trial
        n_out += (trial > env_pos[a]) | (trial < -env_neg[a])
    return n_out


@phase_njit
def bend_exact(dphi, M, m_old, k_next, pk_pos, pk_neg, yielded, ke, knl, ku):
    """The exact bending law (bending.py) on every connection at once: bending_step has no
    branch, so this is one SIMD loop too."""
    for a in range(M.shape[0]):
        M[a], pk_pos[a], pk_neg[a], yielded[a] = bending_step(
            m_old[a], dphi[a], ke[a], knl[a], ku[a], pk_pos[a], pk_neg[a], yielded[a])
        k_next[a] = ku[a] if yielded[a] else ke[a]


@phase_njit
def shear_and_end_forces(w, th, M, m_old, dphi, s_prev, rupt_lim, e_bend, e_shear, t_pad,
                         mi_pad, mj_pad, l, ks, M_max):
    """Shear, this step's bending and shear work, and the end forces of each connection
    (SIMD).  Returns how many connections may set a new largest |M| (above ``M_max``) or
    reach M_Rupt: the exact tests (peaks.py) run only if there is one."""
    n_chk = 0
    for a in range(M.shape[0]):
        m_new = M[a]
        am = abs(m_new)
        n_chk += (am > M_max) | (am >= rupt_lim[a])
        e_bend[a] = 0.5 * (m_old[a] + m_new) * dphi[a]
        s = w[a + 1] - w[a] - 0.5 * l[a] * (th[a] + th[a + 1])
        T = ks[a] * s
        e_shear[a] = 0.5 * ks[a] * (s * s - s_prev[a] * s_prev[a])
        s_prev[a] = s
        t_pad[a + 1] = T
        tl = 0.5 * l[a] * T
        mi_pad[a + 1] = tl + m_new
        mj_pad[a + 1] = tl - m_new
    return n_chk


@phase_njit
def damping_work(vth_sync, cd, dphi, md_prev, e_damp):
    """Each connection's damping work over the step, by the trapezoidal rule on the
    centred damping moment c_d dphi/dt."""
    for a in range(dphi.shape[0]):
        md = cd[a] * (vth_sync[a + 1] - vth_sync[a])
        e_damp[a] = 0.5 * (md_prev[a] + md) * dphi[a]
        md_prev[a] = md


@phase_njit
def recoverable_energy(M, s_prev, yielded, ke, ku, ks, elastic):
    """Strain energy [J] the stem would give back on unloading: M^2 / (2 k) on each
    connection's present elastic slope (k_Elast, or k_Unld once yielded), plus the shear
    energy."""
    e_rec = 0.0
    for a in range(M.shape[0]):
        k_in = ke[a] if (elastic or not yielded[a]) else ku[a]
        e_rec += 0.5 * M[a] * M[a] / k_in + 0.5 * ks[a] * s_prev[a] * s_prev[a]
    return e_rec
