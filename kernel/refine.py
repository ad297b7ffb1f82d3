"""Per-case error control of dp_norm: estimate the discretization error, refine until small.

A case is run at ``N`` nodes and at the companion resolutions with half and (when it has a
node at mid-span, N - 1 a multiple of 8) a quarter of the segments. The time step is tied
to the segment length (``stepsize``: the stability limit of the stiffest connection scales
with l; the implicit step, ``scene._implicit_step``, is kept in proportion to l too), so
halving the segments doubles l and dt together and the whole discretization coarsens by 2
(the estimate holds the time step's error with the chain's); the scheme is second order in both (docs/model.md section 6 (time integration and stopping)), so the error of
the finest run is estimated by Richardson's rule from the pair (fine, half)

    e_pair = |d(N) - d(N/2)| / (2^p - 1),   p = ORDER = 2,

and, because dp_norm does not converge monotonically in every regime (the timing of a
later contact, the connection where the yield starts move with the mesh, so two levels
can agree by accident), also from the coarser pair (N/2, N/4) carried down by the order:

    e_prev = |d(N/2) - d(N/4)| / (2^p - 1) / 2^p,

counted also when the quarter's outcome differs from the half's: the half is then not
known to be in the asymptotic range either (on the default grid a first-contact rupture,
D_b 0.958 m, D_t 0.55 m, 20 m/s, whose N = 21 run breaks between contacts, has N = 41 and
81 agreeing to 1.1e-3 by accident: its error at 81 is 3.3e-3, the pair alone estimated
7.2e-4; benchmarks/refine_replay.py).

The estimate is SAFETY x max(e_pair, e_prev), at least FLOOR, and at least MULTI_FLOOR for
a case with two or more contacts (see the constants for the measurements behind them). A
run of fewer than MIN_STEPS steps is not accepted either: the event that ends it is not
resolved in time. A case with two or more contacts is not accepted below ``N_multi`` nodes
whatever its estimate: the later contacts start from the stem's vibration, which the
coarse chains do not resolve, and their dp_norm can agree between two or three coarse
levels and then move by 1e-3 at the next (the benchmarks show such cases; no estimate from
the coarse levels can see it). A pair whose outcome differs (status, the contact that
broke the stem, group or zone) is not in the asymptotic range: its estimate is the full
difference |d(N) - d(N/2)| (at least), so the case is refined. The reported case is always
the finest run made; its error estimate is reported beside it (``dp_norm_error``) and
nothing is extrapolated, so every output belongs to one run.

Runs that are never reported end as soon as the block has left for good, without following
the free stem until it settles (``simulate_once(cut_at=...)``; 70 % of an intact
multi-contact run's steps come after its last contact, 93 % of a single contact's, on the
default grid at N = 81): the companions at the start, and a run below ``N_multi`` once it has
two contacts (it cannot be accepted) unless it is the last level.  What they are used
for, dp_norm and the contacts, is final then (the block flies on at constant velocity and
the stop rule's bound says the stem cannot reach it again), so every estimate is the one
the whole runs would give; their M_max and zone are not final, so a pair with a cut run
compares status, rupture contact and group only.  (``status_changed`` compares with the
first run's status at its end, which for a cut run is before a rupture of the free stem
could happen; none is known on the default grid.)

A case whose estimate exceeds ``dp_tolerance`` is rerun with twice the segments (the old
fine and half runs become the new half and quarter companions: one new run per level)
until the estimate meets the tolerance or the next level would exceed ``N_max``; then the
case says so (``dp_converged`` = 0).  ``dp_tolerance`` = 0 makes one run at ``N`` and
nothing else, exactly as without error control.
"""
from __future__ import annotations

import dataclasses
import math
from typing import Callable

from .case import Case
from .groups import GroupRule
from .params import ModelParams
from .result import CaseResult

ORDER = 2.0        # observed order of dp_norm in N: median 2.1 (benchmarks/results/reference.md)
SAFETY = 2.0       # factor on the Richardson estimate (benchmarks/speed_vs_error.py: with 1,
#                    a quarter of the benchmark cases had a true error above the estimate)
FLOOR = 1e-4       # least estimate: below it the levels wiggle (1e-5 .. 1e-4, sign changing)
#                    without converging, and the companions cannot see the wiggle
MIN_STEPS = 100    # fewest steps of an accepted run: a stem that breaks within a few dozen
#                    steps (D_b 1.24 m on D_t 0.20-0.25 m at 30 m/s: 35 steps at N = 41) has
#                    its rupture instant 25 % off, and two such levels can agree by accident
MULTI_FLOOR = 2e-3  # least estimate of a case with two or more contacts: their dp_norm jumps
#                    by up to 2.6e-3 between N = 161 and 321 and 1.5e-3 between 641 and
#                    1281 (reference.md: the cases flagged not converged are all such),
#                    unseen by the coarser levels

RunOnce = Callable[[Case, ModelParams, GroupRule, float, int], CaseResult]


def coarser(N: int) -> int:
    """Nodes of the chain with half the segments of an N-node chain."""
    return (N - 1) // 2 + 1


def finer(N: int) -> int:
    """Nodes of the chain with twice the segments."""
    return 2 * (N - 1) + 1


def outcome(r: CaseResult) -> tuple:
    """What must not change between two resolutions in the asymptotic range."""
    return (r.status, r.rupture_contact, r.group, r.zone)


def same_outcome(a: CaseResult, b: CaseResult) -> bool:
    """``outcome`` equal; a run cut before the free stem settled has no final zone, so a
    pair with one is compared without it."""
    if a.cut or b.cut:
        return outcome(a)[:3] == outcome(b)[:3]
    return outcome(a) == outcome(b)


def estimate(fine: CaseResult, half: CaseResult, quarter: CaseResult | None) -> float:
    """Estimated absolute error of ``fine.dp_norm`` (dp_norm units); inf when a dp_norm is
    not finite (an unstable run)."""
    d_f, d_h = fine.dp_norm, half.dp_norm
    if not (math.isfinite(d_f) and math.isfinite(d_h)):
        return math.inf
    ratio = 2.0 ** ORDER - 1.0
    diff = abs(d_f - d_h)
    est = diff / ratio
    if quarter is not None and math.isfinite(quarter.dp_norm):
        est = max(est, abs(d_h - quarter.dp_norm) / ratio / 2.0 ** ORDER)
    est = max(SAFETY * est, MULTI_FLOOR if fine.n_contacts >= 2 else FLOOR)
    if not same_outcome(fine, half):
        est = max(est, diff)
    return est


def accepted(fine: CaseResult, est: float, p: ModelParams) -> bool:
    """Whether ``fine`` may be reported as meeting the tolerance: its estimate is within
    it, it took at least MIN_STEPS steps, and a case with two or more contacts has at least
    ``p.N_multi`` nodes."""
    return (est <= p.dp_tolerance and fine.steps >= MIN_STEPS
            and (fine.n_contacts < 2 or fine.N >= p.N_multi))


def levels(p: ModelParams) -> list[int]:
    """The resolutions error control may use for ``p``: N, 2(N-1)+1, ... <= N_max."""
    out = [p.N]
    while finer(out[-1]) <= p.N_max:
        out.append(finer(out[-1]))
    return out


def controlled(case: Case, params: ModelParams, rule: GroupRule, series_dt: float,
               run_once: RunOnce) -> CaseResult:
    """``run_once`` under error control (see the module docstring)."""
    tol = params.dp_tolerance
    if tol == 0.0:
        return run_once(case, params, rule, series_dt)
    single = params.replace(dp_tolerance=0.0)

    def run(N: int, series: float = 0.0, cut_at: int = 0) -> CaseResult:
        return run_once(case, single.replace(N=N), rule, series, cut_at)

    todo = levels(params)

    def fine_cut(k: int) -> int:
        # a run below N_multi with two contacts cannot be accepted: unless it is the last
        # level, it may end once the block has left (it will only be a companion)
        return 2 if todo[k] < params.N_multi and k + 1 < len(todo) else 0

    # time histories (series_dt) only in the runs that may be reported, not in the
    # companions; the quarter companion only where it has a node at mid-span
    quarter = run(coarser(coarser(params.N)), cut_at=1) if (params.N - 1) % 8 == 0 else None
    half = run(coarser(params.N), cut_at=1)
    fine = run(todo[0], series_dt, fine_cut(0))
    first_status = fine.status
    wall = (quarter.wall_time if quarter else 0.0) + half.wall_time + fine.wall_time
    est = estimate(fine, half, quarter)
    for k in range(1, len(todo)):
        if accepted(fine, est, params):
            break
        quarter, half = half, fine
        fine = run(todo[k], series_dt, fine_cut(k))
        wall += fine.wall_time
        est = estimate(fine, half, quarter)
    met = accepted(fine, est, params)
    message = fine.message
    if not met:
        message += f"; dp_tolerance {tol:g} not met at N_max (estimate {est:.2g}" + (
            f", {fine.n_contacts} contacts below N_multi)" if est <= tol else ")")
    return dataclasses.replace(
        fine, params=params, message=message, dp_converged=int(met),
        status_changed=int(fine.status != first_status),
        values={**fine.values, "dp_norm_error": est, "wall_time": wall})
