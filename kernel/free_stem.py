"""The free stem on a coarser chain: once the block has left for good, only M_max, the
deflection under the load and the zone can still change (docs/model.md section 12
(discretization)), so the run may go on on the nested chain of ``free_stem_nodes`` nodes,
with a step as much longer as its stability allows.

The fine run stops where the stop rule first shows the block cannot come back (a cut run,
``LoopInputs.cut_at`` = 1, which hands on its state after the drift: positions at x_{n+1},
velocities at v_{n+1/2}, the connections' moments and strains at x_n).  The coarse chain's
nodes are fine nodes (the levels nest), so its state is carried over node by node and
connection by connection:
  - displacements and their velocities: the fine ones at the coarse nodes;
  - rotations and their velocities: the fine ones at the coarse nodes, changed as little as
    possible (least squares) so that each coarse connection's shear strain, and its rate,
    is the sum of its fine connections' (the same shear force).  Sampled as they are, the
    rotations would put the trapezoid rule's error into the coarse shear strains, which then
    ring at the chain's highest frequency (shear against rotary inertia) for a few ms: on
    the default grid the energy residual reached 1.6e-3 that way, 6.3e-4 with the match;
  - a coarse connection spans whole fine ones, and takes their moment averaged over their
    lengths (the moment at its centre, for a moment linear along the span), the furthest
    envelope points either of them reached and whether either yielded; its rotation and
    shear strain at x_n are its own, so the next step's increments are its own too.

Energy: the works go on adding up; the stem's kinetic energy jumps with the coarser mass
lumping and with the shortest waves the coarse chain cannot carry, and that jump is
booked as ``E_shift`` in the energy balance.  The velocities are moved from the fine
run's half step to the coarse run's (``coarse_state``); the residual then measures the
integration error plus the coarse chain's start from a state that is not quite its own.  The strain energy of the
coarse state differs from the fine one too; that is the hand-over's approximation, which
the accuracy benchmarks measure on M_max, w_mid_max and the zone.
"""
from __future__ import annotations

import math

import numpy as np

from . import layout as Y
from .connections import new_links
from .motion import new_nodes


class NotNested(ValueError):
    """The coarse chain has a node that is not a node of the fine one."""


def node_map(x_fine: np.ndarray, x_coarse: np.ndarray) -> np.ndarray:
    """Index into the fine chain of each coarse node (positions [m]); NotNested if some
    coarse node is not a fine one."""
    idx = np.searchsorted(x_fine, x_coarse - 1e-9 * x_fine[-1])
    idx = np.minimum(idx, len(x_fine) - 1)
    if not np.allclose(x_fine[idx], x_coarse, rtol=0.0, atol=1e-9 * x_fine[-1]):
        raise NotNested("the free stem's coarse chain is not nested in the fine chain")
    return idx


def shear_matched(theta: np.ndarray, w: np.ndarray, s: np.ndarray, l: np.ndarray,
                  nr: int) -> np.ndarray:
    """The rotations closest to ``theta`` (least squares) that give each connection the
    shear strain ``s`` [m] with displacements ``w``: w_{j+1} - w_j - l_j (theta_j +
    theta_{j+1}) / 2 = s_j.  Rotations from index ``nr`` on are held (zero).  Works the
    same on velocities (rates of w, theta and s)."""
    na = len(l)
    A = np.zeros((na, nr))
    for j in range(na):
        A[j, j] = 0.5 * l[j]
        if j + 1 < nr:
            A[j, j + 1] = 0.5 * l[j]
    t0 = np.array(theta[:nr], dtype=float)
    r = (w[1:] - w[:-1] - s) - A @ t0
    out = np.array(theta, dtype=float)
    out[:nr] = t0 + A.T @ np.linalg.solve(A @ A.T, r)
    out[nr:] = 0.0
    return out


def kinetic_energy(node: np.ndarray, vw: np.ndarray, vth: np.ndarray) -> float:
    """Kinetic energy [J] (model share) of velocities ``vw``, ``vth`` on chain ``node``."""
    return float(0.5 * np.sum(node[Y.N_M] * vw * vw) + 0.5 * np.sum(node[Y.N_J] * vth * vth))


def coarse_state(fine, coarse, carry, lk, nd, h_f: float, h_c: float, elastic: bool):
    """The coarse chain's (carry, Links, Nodes) from the fine run's handed-on state; see
    the module docstring.  ``h_f`` [s]: the fine run's step (its last drift is undone to
    get the positions at x_n, where the moments and strains were taken); ``h_c`` [s]: the
    coarse run's (the handed-on velocities are moved to its half step)."""
    xf = fine.node[Y.N_X]
    xc = coarse.node[Y.N_X]
    idx = node_map(xf, xc)
    if len(idx) == len(xf):
        return carry, lk, nd         # the same chain: the state goes on as it is
    nn = len(xc)
    nr = nn - 1 if coarse.half else nn
    conn = coarse.conn
    l = conn[Y.C_L]

    starts = idx[:-1]
    lf = fine.conn[Y.C_L]
    w = nd.w[idx].copy()
    vw = nd.vw[idx].copy()
    w_n = w - h_f * vw
    # node rotations such that each coarse connection's shear strain is the sum of its fine
    # connections' (the same shear force), and likewise its rate: the fine rotations
    # sampled at the coarse nodes put the trapezoid rule's error, O(l^3 d3w/dx3), into the
    # coarse shear strains, which then ring at the chain's highest (shear-rotation)
    # frequency for some ms after the hand-over
    th_n = shear_matched(nd.th[idx] - h_f * nd.vth[idx], w_n,
                         np.add.reduceat(lk.s_prev, starts), l, nr)
    vth = shear_matched(nd.vth[idx], vw, np.add.reduceat(
        nd.vw[1:] - nd.vw[:-1] - 0.5 * lf * (nd.vth[:-1] + nd.vth[1:]), starts), l, nr)
    th = th_n + h_f * vth
    vth_sync = nd.vth_sync[idx] + (vth - nd.vth[idx])
    if nr < nn:                     # the half model's mid-span rotation is held
        vth_sync[nr:] = 0.0
    # The velocities are v(t_{n+1} - h_f/2); the coarse run's first kick, at t_{n+1}, takes
    # them as v(t_{n+1} - h_c/2): moved by (h_f - h_c)/2 times the acceleration of the
    # fine run's last kick, 2 (v_{n+1/2} - v_n) / h_f.  Left as they were, a leapfrog
    # whose step changes errs at first order there (the residual after the hand-over
    # grew with the step ratio: 2.2e-3 at a coarse step twice the fine one, 1.2e-4 at
    # about the same, stepping = implicit).
    m_f = fine.node[Y.N_M]
    vw_sync = np.sign(nd.vw) * np.sqrt(2.0 * nd.e_kin / np.where(m_f > 0, m_f, 1.0))
    shift = (h_f - h_c) / h_f
    vw_c = vw + shift * (nd.vw - vw_sync)[idx]
    vth_c = vth + shift * (nd.vth - nd.vth_sync)[idx]
    if nr < nn:
        vth_c[nr:] = 0.0
    M = np.add.reduceat(lk.M * lf, starts) / np.add.reduceat(lf, starts)
    phi_prev = th_n[1:] - th_n[:-1]
    s_prev = w_n[1:] - w_n[:-1] - 0.5 * l * (th_n[:-1] + th_n[1:])
    md_prev = conn[Y.C_CD] * (vth_sync[1:] - vth_sync[:-1])
    # the coarse chain's arrays as a fresh run makes them (the envelope sharing the envelope
    # points' arrays), then the carried state written into them
    links = new_links(conn, elastic)
    links.phi_prev[:] = phi_prev
    links.s_prev[:] = s_prev
    links.M[:] = M
    links.m_old[:] = M
    links.md_prev[:] = md_prev
    links.pk_pos[:] = np.maximum.reduceat(lk.pk_pos, starts)
    links.pk_neg[:] = np.maximum.reduceat(lk.pk_neg, starts)
    links.yielded[:] = np.logical_or.reduceat(lk.yielded, starts)
    links.k_next[:] = np.where(links.yielded, conn[Y.C_KU], conn[Y.C_KE])
    nodes = new_nodes(nn, nr)
    nodes.w[:] = w
    nodes.th[:] = th
    nodes.vw[:] = vw_c
    nodes.vth[:] = vth_c
    nodes.vth_sync[:] = vth_sync
    nodes.vth_pad[1:nr + 1] = vth_c[:nr]
    nodes.fd_ends[:] = nd.fd_ends
    # the kinetic energies at t_n, from the centred velocities as the loop takes them: the
    # fine chain's is the carry's; the coarse chain's from the same centred velocities at
    # its nodes (translations: their magnitude from the fine run's e_kin, the sign of
    # v_{n+1/2}).  What the coarse chain cannot carry (the fine chain's shortest waves) is
    # booked here, not lost from the balance.
    jump = carry.ke_stem - kinetic_energy(coarse.node, vw_sync[idx], vth_sync)
    return carry._replace(E_shift=carry.E_shift + jump), links, nodes


def go_on(carry, t_next: float, h: float, t_max: float):
    """The carry and the step count of the coarse run: its first step (n = 1) at
    ``t_next`` [s], the fine run's next step, then steps of ``h`` [s] up to ``t_max``."""
    t_origin = t_next - h
    n_steps = int(math.ceil((t_max - t_origin) / h))
    return carry._replace(t_origin=t_origin, n_first=1), max(n_steps, 1)
