"""Run one case: scene -> numba loop -> CaseResult, under error control (kernel/refine.py)."""
from __future__ import annotations

import contextlib
import time

import numpy as np

from . import layout as Y
from .case import Case
from .groups import GroupRule
from .free_stem import coarse_state, go_on
from .integrate import integrate, integrate_from, integrate_handing_on
from .jit import cache_is_filled, loading_without_registries, without_blas_probe
from .params import ModelParams
from .refine import controlled
from .result import CaseResult, build_result
from .scene import build_scene

SERIES_COLUMNS: tuple[tuple[str, str, str], ...] = (
    ("t", "s", "time since first touch"),
    ("F", "N", "contact force"),
    ("alpha", "m", "indentation y_b - w_mid (contact while > 0)"),
    ("y_b", "m", "block displacement"),
    ("v_b", "m s-1", "block velocity"),
    ("w_mid", "m", "displacement under the block (mid-span for a centred hit)"),
    ("v_mid", "m s-1", "velocity under the block (mid-span for a centred hit)"),
    ("M_mid", "N m", "bending moment of the connection next to mid-span"),
    ("W_Ext", "J", "external work on the block, -Delta E_k(block)"),
    ("W_bend", "J", "bending strain work"),
    ("W_shear", "J", "shear strain work"),
    ("W_Cont", "J", "contact work"),
    ("dE_k_stem", "J", "stem kinetic energy change"),
    ("W_Damp", "J", "energy dissipated by bending damping"),
    ("residual", "1", "energy-balance residual / E_in"),
    ("W_Supp", "J", "work of the supports (stored + dissipated)"),
)
assert len(SERIES_COLUMNS) == Y.N_SERIES


def simulate(case: Case, params: ModelParams = ModelParams(), rule: GroupRule = GroupRule(),
             series_dt: float = 0.0) -> CaseResult:
    """Simulate ``case``; ``series_dt`` [s] > 0 also returns time histories sampled at
    about that interval.  Raises ParameterError for a case above ``params.max_R_D``.
    With ``params.dp_tolerance`` > 0 the case is run at several resolutions and the finest
    is reported with its dp_norm error estimate (kernel/refine.py); with 0, once at
    ``params.N``.  ``wall_time`` is the loops' own time: compiling or loading them is done
    before, once."""
    case.check_ratio(params.max_R_D)
    return controlled(case, params, rule, series_dt, simulate_once)


def simulate_once(case: Case, params: ModelParams = ModelParams(), rule: GroupRule = GroupRule(),
                  series_dt: float = 0.0, cut_at: int = 0) -> CaseResult:
    """One run at ``params.N`` (``params.dp_tolerance`` is not looked at).  ``cut_at`` >= 1:
    end the run as soon as the block has left for good after at least that many contacts,
    before the free stem settles (``CaseResult.cut``; for error control's companion runs,
    which need only dp_norm and the contacts: these are final then)."""
    case.check_ratio(params.max_R_D)
    if not _compiled:
        warm_up()
    # the free stem on a coarser chain: the fine run stops at the escape (cut at the first
    # contact) and hands on, unless it is a run that was to be cut then anyway
    coarsen = (params.free_chain_N(params.N) < params.N and params.free_stem == "settle"
               and params.early_stop)
    scene = build_scene(case, params, series_dt, 1 if coarsen else cut_at)
    stem = scene.stem
    contacts, series, out = _buffers(scene, params.max_contacts)
    t0 = time.perf_counter()
    if not coarsen:
        n_rec = integrate(stem.conn, stem.node, scene.inputs, contacts, series, out)
    else:
        n_rec, carry, lk, nd = integrate_handing_on(stem.conn, stem.node, scene.inputs,
                                                    contacts, series, out)
        if out[Y.O_CUT] and not 0 < cut_at <= out[Y.O_N_CONTACTS]:
            n_rec, series = _free_stem_coarse(case, params, series_dt, scene, carry, lk, nd,
                                              contacts, series, n_rec, out)
    wall = time.perf_counter() - t0
    hist = None
    if len(series):
        hist = {name: series[:n_rec, k].copy() for k, (name, _, _) in enumerate(SERIES_COLUMNS)}
    return build_result(case, params, rule, out, contacts, dt=scene.dt, M_Elast=stem.M_Elast,
                        M_Rupt=stem.M_Rupt, wall_time=wall, series=hist)


def _free_stem_coarse(case, params, series_dt, scene, carry, lk, nd, contacts, series,
                      n_rec, out):
    """Go on from the fine run that stopped at the escape (``out`` says so) on the chain
    ``params.free_chain_N``, to the end of the run (free_stem.py).
    Fills ``out`` as one run would; returns (series rows, series)."""
    coarse_p = params.replace(N=params.free_chain_N(params.N), free_stem_nodes=0,
                              dp_tolerance=0.0)
    coarse = build_scene(case, coarse_p, series_dt, free=True)
    carry, links, nodes = coarse_state(scene.stem, coarse.stem, carry, lk, nd, scene.dt,
                                       coarse.dt, params.bending == "elastic")
    t_next = carry.t_origin + carry.n_first * scene.dt
    carry, n_steps = go_on(carry, t_next, coarse.dt, params.t_max)
    inputs = coarse.inputs._replace(n_steps=n_steps, cut_at=0)
    steps_fine = out[Y.O_STEPS]
    rows = series
    if len(series):
        # the coarse run's rows follow the fine run's, at its own step
        n_more = n_steps // inputs.rec_every + 2 if inputs.rec_every else 0
        rows = np.zeros((n_rec + n_more, Y.N_SERIES))
        rows[:n_rec] = series[:n_rec]
    n_more, _ = integrate_from(coarse.stem.conn, coarse.stem.node, inputs, carry, links,
                               nodes, contacts, rows[n_rec:], out)
    out[Y.O_STEPS] += steps_fine
    return n_rec + n_more, rows


def _buffers(scene, max_contacts: int):
    contacts = np.full((max_contacts, Y.N_CONTACT_FIELDS), np.nan)
    rec_every = scene.inputs.rec_every
    n_rec_max = scene.n_steps // rec_every + 2 if rec_every else 0
    return contacts, np.zeros((n_rec_max, Y.N_SERIES)), np.zeros(Y.N_OUT)


_compiled = False


def warm_up() -> float:
    """Compile the loop, or load it from the cache; returns the seconds it took."""
    global _compiled
    t0 = time.perf_counter()
    scene = build_scene(Case(0.6, 0.6, 5.0), ModelParams(N=5, t_max=1e-3, dp_tolerance=0.0))
    lean = loading_without_registries(integrate_from) if cache_is_filled() else \
        contextlib.nullcontext()
    with without_blas_probe(), lean:
        integrate(scene.stem.conn, scene.stem.node, scene.inputs, *_buffers(scene, 1))
    _compiled = True
    return time.perf_counter() - t0
