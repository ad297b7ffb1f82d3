"""From a case and the model parameters to the plain arrays the numba loop runs on.

The stem part depends only on D_t and the parameters, and a sweep has few stem diameters,
so it is built once per (D_t, parameters) and reused (``functools.lru_cache``, large enough
for every level, the free stem's chain and every D_t of a sample at once; both keys are
frozen, hashable values).
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Optional

import numpy as np

from . import layout as Y
from .case import Case
from .contact import contact_modulus, hertz_contact_time
from .params import N_DEFAULT, ModelParams
from .supports import KIND_CABLE, KIND_PINNED, KIND_SPRING, kind_code, support_flexibility
from .stepsize import (chain_gershgorin_rows, contact_tangent_bound, omega_max_bound,
                       omega_max_bound_between, stable_dt)


@dataclass(frozen=True)
class Stem:
    """The discrete chain of one stem diameter (model share: half chain in the half model)."""

    conn: np.ndarray          # (N_CONN_ROWS, n_conn), layout.C_*
    node: np.ndarray          # (N_NODE_ROWS, n_nodes), layout.N_*
    half: bool
    contact_node: int         # the load's node, or the node left of it (xi > 0)
    xi: float                 # the load at x_ic + xi l (linear interpolation: hat functions)
    scale: float              # model -> full-stem factor for forces and energies
    gershgorin_rows: np.ndarray
    explicit_rows: np.ndarray  # the rows of what stepping = implicit leaves explicit (supports)
    flexibility_soft: float   # [m/N] mid-span flexibility of the model, softest bending slope
    settle_time: float        # [s]
    M_Elast: float            # [N m]
    M_Rupt: float             # [N m]
    omega_1: float            # [rad/s] Euler-Bernoulli fundamental angular frequency
    mid_weights: Optional[tuple[float, float, float]]   # load-point moment extrapolation, or None
    right_weights: Optional[tuple[int, float, float, float]]   # (start offset, weights), right side


@functools.lru_cache(maxsize=1024)
def build_stem(D_t: float, p: ModelParams) -> Stem:
    """The chain of a stem of diameter ``D_t`` [m] (nodes: ``node_positions``).  A
    decayed stem (docs/model.md section 13 (service life)) carries bending and shear on its sound core of
    diameter D_core = D_t - 2 d, and keeps the whole section's mass and rotary inertia,
    the shell at its own density."""
    p.check_core(D_t)
    D_core = p.core_diameter(D_t)
    A = math.pi * D_core ** 2 / 4.0
    I = math.pi * D_core ** 4 / 64.0
    rho_A, rho_I = section_inertia(D_t, p)
    G = p.MOE / (2.0 * (1.0 + p.nu))
    half = p.half_chain
    x = node_positions(p)
    n_nodes = len(x)
    # the mid-span node (where a centred hit lands): the last one of the half model
    mid = n_nodes - 1 if half else int(np.argmin(np.abs(x - 0.5 * p.L)))
    l = np.diff(x)
    n_conn = n_nodes - 1

    conn = np.empty((Y.N_CONN_ROWS, n_conn))
    conn[Y.C_L] = l
    conn[Y.C_KS] = p.kappa * G * A / l
    conn[Y.C_KE] = p.MOE * I / l
    conn[Y.C_KNL] = p.E_NL * I / l
    conn[Y.C_KU] = p.E_Unld * I / l
    M_Elast = p.sigma_Elast * I / (D_core / 2.0)
    M_Rupt = p.sigma_Rupt * I / (D_core / 2.0)
    conn[Y.C_ME] = M_Elast
    conn[Y.C_MR] = M_Rupt
    conn[Y.C_CD] = p.beta * conn[Y.C_KE]
    conn[Y.C_X] = 0.5 * (x[:-1] + x[1:])

    # Lumped masses: each node carries the half-lengths of its connections, so the end nodes
    # (and, in the half model, the mid-span node, whose other half is the mirror) get half.
    share = np.zeros(n_nodes)
    share[:-1] += 0.5 * l
    share[1:] += 0.5 * l
    node = np.empty((Y.N_NODE_ROWS, n_nodes))
    node[Y.N_M] = rho_A * share
    node[Y.N_J] = rho_I * share
    node[Y.N_X] = x
    node[Y.N_INVM] = 1.0 / node[Y.N_M]
    kind = kind_code(p.supports)
    ends = [0] if half else [0, n_nodes - 1]
    if kind == KIND_PINNED:
        node[Y.N_INVM, ends] = 0.0          # the supports hold w
    if half:
        contact_node, xi = n_nodes - 1, 0.0
    else:
        contact_node, xi = load_node(x, p.x_load)

    explicit_rows = np.zeros(2 * n_nodes)
    rows = chain_gershgorin_rows(conn, node, half, contact_node,
                                 p.stepping != "explicit")
    if kind != KIND_PINNED:
        # the spring or tie couples the end's w to the ground only: its Gershgorin row
        # gains k / m (the dashpot is centred, so it does not limit the step)
        rows[[2 * e for e in ends]] += p.k_support / node[Y.N_M, ends]
        explicit_rows[[2 * e for e in ends]] += p.k_support / node[Y.N_M, ends]

    # Mid-span flexibility by virtual work (the simply supported chain is statically
    # determinate): a unit load at mid-span gives each connection the moment m_a and shear
    # t_a of the beam, sampled at its centre.  Softest slope: k_NL (k_Elast when elastic).
    k_soft = conn[Y.C_KE] if p.bending == "elastic" else conn[Y.C_KNL]
    xc = conn[Y.C_X]
    if half:
        m_unit, t_unit = xc, np.ones(n_conn)         # the half model carries the whole unit load
    elif p.centred:
        m_unit, t_unit = 0.5 * np.minimum(xc, p.L - xc), 0.5 * np.ones(n_conn)
    else:
        m_unit, t_unit = split_load_unit(x, xc, contact_node, xi, p.L)
    flex = float(np.sum(m_unit ** 2 / k_soft + t_unit ** 2 / conn[Y.C_KS]))
    # springs: the support reactions to the unit load add r^2 / k each (the rest state of
    # the bound has the springs unstretched); a cable's stem can leave as a whole, for
    # which no flexibility bounds the reach (integrate.py: the rule waits for t_max)
    if kind == KIND_SPRING:
        r_right = p.x_load / p.L
        flex += support_flexibility(kind, p.k_support,
                                    (1.0,) if half else (1.0 - r_right, r_right))

    # The moment at the mid-span node by quadratic (Lagrange) extrapolation from the three
    # connection centres nearest the load: the moment is smooth on each side of the load,
    # so the error is O(l^3) (weights 15/8, -5/4, 3/8 on a uniform chain).  Stems with
    # fewer than three connections a side (N < 7) use as many as they have.
    # Off-centre the same at the load point: from the three connections wholly on each
    # side of it (a load between nodes leaves out the connection it sits on).
    mid_weights = None
    right_weights = None
    if p.moment_estimate == "midspan":
        if p.centred:
            k = min(3, mid)
            xs = [conn[Y.C_X, mid - 1 - j] for j in range(k)]
            mid_weights = _lagrange_to(x[mid], xs)
            right_weights = (0,) + mid_weights
        else:
            x_p = p.x_load
            left = [conn[Y.C_X, a] for a in range(contact_node - 1, -1, -1)][:3]
            start = 0 if xi == 0.0 else 1
            right = [conn[Y.C_X, a] for a in range(contact_node + start, n_conn)][:3]
            mid_weights = _lagrange_to(x_p, left)
            right_weights = (start,) + _lagrange_to(x_p, right)

    e_free = p.MOE if p.bending == "elastic" else min(p.MOE, p.E_Unld)
    omega_1 = (math.pi / p.L) ** 2 * math.sqrt(e_free * I / rho_A)
    # The free stem has passed its peak once the higher modes are gone: settle_periods
    # fundamental periods, and at least until the third mode (the first higher mode a
    # mid-span load excites, omega_3 = 9 omega_1) has decayed to 1 % under the bending
    # damping (modal damping rate beta omega^2 / 2).  Without damping nothing decays: the
    # settle time is infinite and the run goes on to t_max.
    # (an off-centre hit excites the second mode too, omega_2 = 4 omega_1)
    decay_rate_3 = 0.5 * p.beta * ((9.0 if p.centred else 4.0) * omega_1) ** 2
    omega_low = omega_1
    settle_extra = 0.0
    if kind == KIND_SPRING:
        # the stem bouncing on its springs adds a mode the bending damping does not touch:
        # the periods are counted at Dunkerley's lower bound of the fundamental,
        # 1/omega^2 <= 1/omega_1^2 + 1/omega_b^2, omega_b^2 = 2 k / m_stem, and the bounce
        # must decay to 1 % under the dashpots (rate c / m_stem); without dashpots it never
        # does (settle time infinite: the run goes to t_max, where rule (1) decides)
        m_stem = rho_A * p.L
        omega_b2 = 2.0 * p.k_support / m_stem
        omega_low = 1.0 / math.sqrt(1.0 / omega_1 ** 2 + 1.0 / omega_b2)
        settle_extra = math.log(100.0) * m_stem / p.c_support if p.c_support > 0 else math.inf
    elif kind == KIND_CABLE:
        settle_extra = math.inf             # rigid-body motion never decays
    settle = max(p.settle_periods * 2.0 * math.pi / omega_low,
                 math.log(100.0) / decay_rate_3 if decay_rate_3 > 0 else math.inf,
                 settle_extra)
    return Stem(conn=conn, node=node, half=half, contact_node=contact_node, xi=xi,
                scale=2.0 if half else 1.0, gershgorin_rows=rows, explicit_rows=explicit_rows,
                flexibility_soft=flex,
                settle_time=settle,
                M_Elast=M_Elast, M_Rupt=M_Rupt, omega_1=omega_1, mid_weights=mid_weights,
                right_weights=right_weights)


def section_inertia(D_t: float, p: ModelParams) -> tuple[float, float]:
    """Mass per length [kg/m] and rotary inertia per length [kg m] of a stem of diameter
    ``D_t`` [m]: the sound core at rho_t, the decayed shell (if any) at its own density."""
    A = math.pi * D_t ** 2 / 4.0
    I = math.pi * D_t ** 4 / 64.0
    if p.decay_d == 0.0:
        return p.rho_t * A, p.rho_t * I
    D_core = p.core_diameter(D_t)
    A_core = math.pi * D_core ** 2 / 4.0
    I_core = math.pi * D_core ** 4 / 64.0
    rho_s = p.shell_density
    return (p.rho_t * A_core + rho_s * (A - A_core),
            p.rho_t * I_core + rho_s * (I - I_core))


def node_positions(p: ModelParams) -> np.ndarray:
    """Node positions [m] from the left support (to mid-span in the half model).

    uniform: N nodes at spacing h = L/(N-1).  graded: the nodes of that uniform chain
    whose index k is a multiple of 2^b, b = min(floor(d / grading_width), log2
    grading_ratio), d the distance from the load point (the node nearest it, which is
    kept); both supports are kept.  The spacing is h in the band around the load point and
    doubles from band to band.  Levels N and 2(N-1)+1 nest: node k of one is node 2k of
    the next, at the same distance, so it is kept there too."""
    x = np.linspace(0.0, p.L, p.N)
    if p.spacing == "graded":
        h = p.L / (p.N - 1)
        k_p = int(round(p.x_load / h))
        d = np.abs(np.arange(p.N) - k_p) * h
        b = np.minimum(np.floor(d / p.grading_width + 1e-9),
                       round(math.log2(p.grading_ratio))).astype(int)
        keep = np.arange(p.N) % (2 ** b) == 0
        keep[[0, p.N - 1, k_p]] = True
        x = x[keep]
    if p.half_chain:
        x = x[x <= 0.5 * p.L + 1e-12 * p.L]
    return x


def load_node(x: np.ndarray, x_p: float) -> tuple[int, float]:
    """The node j and fraction xi in [0, 1) with x_p = x_j + xi (x_j+1 - x_j); a load
    within 1e-9 of a segment of a node is on that node (xi = 0: the node case exactly)."""
    j = int(np.searchsorted(x, x_p, side="right")) - 1
    j = min(max(j, 0), len(x) - 2)
    l = x[j + 1] - x[j]
    if abs(x_p - x[j]) < 1e-9 * l:
        return j, 0.0
    if abs(x[j + 1] - x_p) < 1e-9 * l:
        return j + 1, 0.0
    return j, (x_p - x[j]) / l


def split_load_unit(x: np.ndarray, xc: np.ndarray, j: int, xi: float, L: float
                    ) -> tuple[np.ndarray, np.ndarray]:
    """Moment and shear at the connection centres ``xc`` of the simply supported chain
    under a unit load shared by nodes j and j + 1 as (1 - xi, xi): the hat functions that
    carry the contact force.  By virtual work, sum m^2/k + t^2/k_s is then the flexibility
    of the load point's displacement interpolated the same way."""
    P = np.zeros(len(x))
    P[j] += 1.0 - xi
    if xi > 0.0:
        P[j + 1] += xi
    R0 = float(np.sum(P * (L - x)) / L)
    left = x[None, :] < xc[:, None]
    m = R0 * xc - np.sum(np.where(left, P[None, :] * (xc[:, None] - x[None, :]), 0.0), axis=1)
    t = R0 - np.sum(np.where(left, P[None, :], 0.0), axis=1)
    return m, t


def _lagrange_to(x_p: float, xs: list[float]) -> tuple[float, float, float]:
    """Weights of the Lagrange polynomial through the points ``xs`` (at most three) at
    ``x_p``, padded with zeros to three."""
    k = len(xs)
    weights = []
    for j in range(k):
        wj = 1.0
        for m_ in range(k):
            if m_ != j:
                wj *= (x_p - xs[m_]) / (xs[j] - xs[m_])
        weights.append(wj)
    return tuple(weights + [0.0] * (3 - k))


@dataclass(frozen=True)
class Scene:
    """Everything the loop needs for one case."""

    stem: Stem
    inputs: Y.LoopInputs      # the loop's scalar inputs
    dt: float                 # [s]
    n_steps: int
    m_b: float                # full block mass [kg]
    k_c: float                # full contact stiffness [N m^-1.5]
    E_in: float               # impact energy [J]
    omega_max: float          # [rad/s] bound used for dt (stepping = implicit: that of the
    #                           part still explicit, the contact and the supports' springs)


def contact_stiffness(case: Case, p: ModelParams) -> float:
    """k_c = (4/3) E_R sqrt(R) [N m^-1.5], sphere of radius D_b/2 on a stem of radius D_t/2."""
    R = 1.0 / (2.0 / case.D_b + 2.0 / case.D_t)
    # the block meets the outer surface: D_t, and the shell's modulus when decayed
    return 4.0 / 3.0 * contact_modulus(p.E_R1, p.nu_1, p.contact_E_R2, p.nu_2) * math.sqrt(R)


def _omega_bound(stem: Stem, rows: np.ndarray, m_mid: float, k_t: float, m_b: float) -> float:
    """The Gershgorin bound [rad/s] of ``rows`` plus the contact of tangent ``k_t``."""
    s = stem.scale
    if stem.xi == 0.0:
        return omega_max_bound(rows, m_mid, k_t / s, m_b / s, stem.contact_node)
    j = stem.contact_node
    return omega_max_bound_between(rows, m_mid, stem.node[Y.N_M, j + 1], stem.xi, k_t, m_b, j)


def _implicit_step(stem: Stem, p: ModelParams, dt_shear: float, m_mid: float, k_t: float,
                   m_b: float, k_c: float, v_in: float, free: bool) -> tuple[float, float]:
    """The step [s] of ``stepping = implicit`` and the bound [rad/s] it keeps below.

    Its scale is the shear-bounded step ``dt_shear`` times ``step_factor``, and it resolves
    the contact: at most the rigid-stem Hertz duration over ``contact_steps``, both in
    proportion to the segment length (relative to N = 81), so that error control's levels
    halve the step with the segments; then at most the stability limit of what stays
    explicit, the contact spring and the supports' springs."""
    dt = p.step_factor * dt_shear
    if not free:
        scale = float(stem.conn[Y.C_L].min()) / (p.L / (N_DEFAULT - 1))
        dt = min(dt, hertz_contact_time(k_c, m_b, v_in) / p.contact_steps * scale)
    omega_e = _omega_bound(stem, stem.explicit_rows, m_mid, k_t, m_b)
    if omega_e > 0.0:
        dt = min(dt, stable_dt(omega_e, p.dt_safety, p.beta, True))
    return dt, omega_e


def build_scene(case: Case, p: ModelParams, series_dt: float = 0.0, cut_at: int = 0,
                free: bool = False) -> Scene:
    """Arrays and step for ``case``; ``series_dt`` [s] > 0 asks for time histories sampled
    at about that interval (never finer than the step); ``cut_at`` >= 1 ends the run once
    the block has left for good after that many contacts (LoopInputs.cut_at).  ``free``:
    the scene of the free stem once the block has left for good (free_stem.py): its step
    is the chain's alone, the contact never closing again."""
    stem = build_stem(float(case.D_t), p)
    m_b = p.rho_b * case.V_b
    k_c = contact_stiffness(case, p)
    crook = p.contact_unloading == "crook"
    k_t = 0.0 if free else contact_tangent_bound(k_c, m_b, case.v_in, crook)
    s = stem.scale
    m_mid = stem.node[Y.N_M, stem.contact_node]
    # The contact spring acts between the block and the mid node; in the half model both
    # carry half (mass, stiffness), so the ratio and hence the frequency are unchanged.
    omega = _omega_bound(stem, stem.gershgorin_rows, m_mid, k_t, m_b)
    dt = stable_dt(omega, p.dt_safety, p.beta, p.damping == "implicit")
    if p.stepping == "implicit":
        dt, omega = _implicit_step(stem, p, dt, m_mid, k_t, m_b, k_c, case.v_in, free)
    n_steps = int(math.ceil(p.t_max / dt))
    rec_every = max(1, int(round(series_dt / dt))) if series_dt > 0 else 0

    mid = stem.mid_weights if stem.mid_weights is not None else (0.0, 0.0, 0.0)
    right = stem.right_weights if stem.right_weights is not None else (0, 0.0, 0.0, 0.0)
    inputs = Y.LoopInputs(
        dt=float(dt), n_steps=int(n_steps), m_b=float(m_b / s), k_c=float(k_c / s),
        v_in=float(case.v_in), crook=bool(crook),
        keep_memory=p.contact_memory == "keep", elastic=p.bending == "elastic",
        centred_damping=p.damping == "implicit",
        implicit_bending=p.stepping == "implicit_bending",
        implicit_stem=p.stepping == "implicit", half=bool(stem.half),
        early_stop=bool(p.early_stop), settle_time=float(stem.settle_time),
        flex_soft=float(stem.flexibility_soft), residual_limit=float(p.residual_limit),
        scale=float(s), rec_every=int(rec_every), ic=int(stem.contact_node),
        xi=float(stem.xi), mid_estimate=stem.mid_weights is not None,
        mid_weights=tuple(float(v) for v in mid), right_offset=int(right[0]),
        right_weights=tuple(float(v) for v in right[1:]),
        support_kind=kind_code(p.supports), k_support=float(p.k_support),
        c_support=float(p.c_support), s_support=float(p.s_support),
        # free_stem = escape: every run ends once the block has left for good
        cut_at=int(max(cut_at, 1) if p.free_stem == "escape" else cut_at))
    return Scene(stem=stem, inputs=inputs, dt=dt, n_steps=n_steps, m_b=m_b, k_c=k_c,
                 E_in=0.5 * m_b * case.v_in ** 2, omega_max=omega)
