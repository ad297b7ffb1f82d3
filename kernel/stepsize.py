"""The stable time step, derived from the model (never typed in).

Leapfrog with a centred damping force is stable while dt < 2 / omega_max, whatever the
(positive) damping: the discrete energy 1/2 v'(M - dt^2/4 K)v + 1/2 x'Kx stays positive
and can only decrease.  omega_max^2 is bounded above by a Gershgorin sum over the rows of
M^-1/2 K M^-1/2, assembled for the free degrees of freedom of the chain plus the block and
the contact at its stiffest possible tangent.  For this chain the top mode is the
alternating rotation mode, which the Gershgorin row of a rotation nearly attains, so the
bound costs little.

With the lagged (explicit) damping force the limit shrinks to
(2 / omega) (sqrt(1 + xi^2) - xi), xi = beta omega / 2, for the top mode.
"""
from __future__ import annotations

import math

import numpy as np

from . import layout as Y
from .bending import stiffest_slopes


def contact_tangent_bound(k_c: float, m_b: float, v_in: float, crook: bool) -> float:
    """Largest tangent stiffness [N/m] the contact can reach.

    The contact cannot hold more recoverable energy than the impact brought in, E_in.  At a
    loading point alpha_m the recoverable energy is (2/7) k_c alpha_m^2.5 with Crook
    unloading and (2/5) k_c alpha_m^2.5 with Hertz unloading, which bounds alpha_m; the
    steepest tangent at or below alpha_m is 2.5 k_c alpha_m^0.5 (Crook unloading) or
    1.5 k_c alpha_m^0.5 (Hertz).
    """
    e_in = 0.5 * m_b * v_in * v_in
    share = 3.5 if crook else 2.5
    alpha_bound = (share * e_in / k_c) ** 0.4
    return (2.5 if crook else 1.5) * k_c * math.sqrt(alpha_bound)


def chain_gershgorin_rows(conn: np.ndarray, node: np.ndarray, half: bool,
                          contact_node: int, implicit_bending: bool = False) -> np.ndarray:
    """Gershgorin row sums of M^-1/2 K M^-1/2 for the chain alone, [rad^2/s^2] per dof
    (dof 2i = w_i, 2i+1 = theta_i); held dofs get 0.

    ``implicit_bending``: K without the bending stiffness, which that stepping treats
    implicitly.  The scheme is then stable for dt < 2 / omega_max of the explicit part
    alone: with M' = M + dt^2/4 K_b (K_b at each connection's stiffest slope, motion.py),
    dt^2 x'(K_s + K) x < 4 x'M'x holds for every x when dt^2 x'K_s x < 4 x'M x and the
    bending tangent K never exceeds K_b."""
    n = node.shape[1]
    ks, l = conn[Y.C_KS], conn[Y.C_L]
    kb = np.zeros(ks.shape[0]) if implicit_bending else stiffest_slopes(conn[Y.C_KE],
                                                                         conn[Y.C_KU])
    ndof = 2 * n
    mass = np.empty(ndof)
    mass[0::2] = node[Y.N_M]
    mass[1::2] = node[Y.N_J]
    free = np.ones(ndof, dtype=bool)
    free[0::2] = node[Y.N_INVM] > 0.0
    if half:
        free[2 * contact_node + 1] = False
    # element matrices: shear k_s g g' with g = (-1, -l/2, 1, -l/2) on (w_i, th_i, w_j, th_j)
    # and bending k_b h h' with h = (0, -1, 0, 1), assembled into a band (a dof couples only
    # to the dofs of its own and neighbouring nodes: offsets -3..3)
    na = n - 1
    g = np.stack([-np.ones(na), -0.5 * l, np.ones(na), -0.5 * l], axis=1)
    h = np.array([0.0, -1.0, 0.0, 1.0])
    ke = ks[:, None, None] * g[:, :, None] * g[:, None, :] + kb[:, None, None] * np.outer(h, h)
    dofs = 2 * np.arange(na)[:, None] + np.arange(4)[None, :]
    r = np.broadcast_to(dofs[:, :, None], ke.shape).ravel()
    c = np.broadcast_to(dofs[:, None, :], ke.shape).ravel()
    band = np.zeros((ndof, 7))
    np.add.at(band, (r, c - r + 3), ke.ravel())
    cols = np.arange(ndof)[:, None] + np.arange(-3, 4)[None, :]
    inside = (cols >= 0) & (cols < ndof)
    cols = np.clip(cols, 0, ndof - 1)
    scaled = np.abs(band) / np.sqrt(mass[:, None] * mass[cols])
    scaled[~(inside & free[cols])] = 0.0
    if half and implicit_bending:
        # the mirror node's w row as the full chain's (its couplings on both sides, to
        # neighbours of twice its half-model mass: sqrt(2) times the half model's), so
        # that the step does not depend on the model; with the bending in the bound the
        # rotations' rows are the largest and this row never sets it
        scaled[2 * contact_node, [0, 1, 2, 4, 5, 6]] *= math.sqrt(2.0)
    rows = scaled.sum(axis=1)
    rows[~free] = 0.0
    return rows


def omega_max_bound(chain_rows: np.ndarray, m_contact: float, k_t: float, m_b: float,
                    contact_node: int) -> float:
    """Upper bound [rad/s] on the highest angular frequency of chain, contact and block,
    from the chain's Gershgorin rows plus the contact spring of tangent ``k_t`` [N/m]
    between the mid-span node (mass ``m_contact``) and the block (mass ``m_b``)."""
    rows = chain_rows.copy()
    cross = k_t / math.sqrt(m_contact * m_b)
    rows[2 * contact_node] += k_t / m_contact + cross
    block_row = k_t / m_b + cross
    return math.sqrt(max(rows.max(), block_row))


def stable_dt(omega_max: float, dt_safety: float, beta: float, implicit_damping: bool) -> float:
    """Time step [s]: dt_safety times the stability limit for ``omega_max`` [rad/s]."""
    limit = 2.0 / omega_max
    if not implicit_damping and beta > 0.0:
        xi = 0.5 * beta * omega_max
        limit *= math.sqrt(1.0 + xi * xi) - xi
    return dt_safety * limit


def omega_max_bound_between(chain_rows: np.ndarray, m_j: float, m_j1: float, xi: float,
                            k_t: float, m_b: float, j: int) -> float:
    """As ``omega_max_bound`` for a contact between nodes j and j + 1 (masses ``m_j``,
    ``m_j1``) at fraction ``xi``: the contact spring k_t g g' with g = (1 - xi, xi, -1) on
    (w_j, w_j+1, block), whose scaled rows add |k_t g_r g_c| / sqrt(m_r m_c)."""
    rows = chain_rows.copy()
    g = np.array([1.0 - xi, xi, -1.0])
    mass = np.array([m_j, m_j1, m_b])
    add = (k_t * np.abs(np.outer(g, g)) / np.sqrt(np.outer(mass, mass))).sum(axis=1)
    rows[2 * j] += add[0]
    rows[2 * (j + 1)] += add[1]
    return math.sqrt(max(rows.max(), add[2]))
