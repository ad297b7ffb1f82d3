"""The corners of the study's ranges: stable, finite, and converging under refinement.

* v_in = 30 m/s, D_b = 1.24 m on D_t = 0.20-0.35 m: breaks during the first contact (R_D up
  to 6.2, beyond the study's 4: allowed with max_R_D);
* D_b = 0.576 m on D_t = 0.80 m at 30 m/s: the stiffest contact;
* R_D = 4 exactly (D_b = 0.8, D_t = 0.2): accepted at the default limit;
* the largest block (1.2407 m) at 5 m/s on the thickest stem: the longest contacts.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from kernel import Case, ModelParams, ParameterError
# single runs at the N asked: these tests are of the numerics, not of the error control
from kernel.run import simulate_once as simulate

WIDE = ModelParams(max_R_D=6.5)


def assert_sane(r):
    """Finite outputs, a decided case, a small energy residual."""
    assert r.status in ("ok", "ruptured"), r.message
    ruptured = r.status == "ruptured"
    for name, v in r.values.items():
        if name in ("t_rupture", "x_rupture") and not ruptured or name == "dp_norm_error":
            assert math.isnan(v), name          # dp_norm_error: a single run has none
        else:
            assert math.isfinite(v), name
    assert r.F_max > 0 and r.alpha_max > 0 and r.w_mid_max > 0 and r.t_c > 0
    assert 0 < r.M_max <= r.M_Rupt
    # same bound as the reference cases: the derived step keeps the integration error
    # (the residual is its measure, O((omega dt)^2)) at or below 1e-4 of E_in; a run whose
    # free stem went on on a coarser chain adds that chain's start (free_stem.py: up to
    # 1e-3 measured)
    handed_over = r.status == "ok" and r.params.free_chain_N(r.N) < r.N
    assert r.energy_residual < (1.5e-3 if handed_over else 1e-4)
    assert np.all(np.isfinite(r.contacts[:, :5]))


@pytest.mark.parametrize("D_t", [0.20, 0.25, 0.30, 0.35])
def test_fast_large_block_on_thin_stems_breaks_in_first_contact(D_t):
    case = Case(D_b=1.24, D_t=D_t, v_in=30.0)
    if case.R_D > 4.0:
        with pytest.raises(ParameterError):
            simulate(case)                       # the study's limit is enforced by default
    r = simulate(case, WIDE)
    assert_sane(r)
    assert r.status == "ruptured" and r.zone == 3 and r.rupture_contact == 1
    assert r.n_contacts == 1 and r.group is None  # course after the break unknown
    assert r.M_max == r.M_Rupt
    assert 0 < r.dp_norm < 0.1                   # the block hardly slows before the break
    assert r.t_rupture == r.t_c


def test_stiffest_contact():
    r = simulate(Case(D_b=0.576, D_t=0.80, v_in=30.0))
    assert_sane(r)
    assert r.status == "ok" and r.n_contacts == 1 and r.group == "A"
    assert 1.0 < r.dp_norm < 2.0


@pytest.mark.parametrize("v_in", [5.0, 30.0])
def test_ratio_four_exactly_accepted(v_in):
    case = Case(D_b=0.8, D_t=0.2, v_in=v_in)
    assert case.R_D == pytest.approx(4.0, rel=1e-15)
    r = simulate(case)                            # default max_R_D = 4: accepted
    assert_sane(r)
    with pytest.raises(ParameterError):
        simulate(Case(D_b=0.8 * (1 + 1e-9), D_t=0.2, v_in=v_in))


def test_longest_contacts():
    r = simulate(Case(D_b=1.2407, D_t=0.80, v_in=5.0))
    assert_sane(r)
    assert r.status == "ok" and r.group == "B"
    assert r.t_c > 0.05


# ---------------------------------------------------------------------------- refinement

RUPTURE = Case(1.24, 0.35, 30.0)
REFINE = [
    # case, options, N sequence, expected order of the N refinement and why
    # smooth elastic-contact responses: the chain is O(l^2) (and dt ~ l, so O(dt^2) too)
    (Case(0.576, 0.80, 30.0), {}, (41, 81, 161), 2.0),
    (Case(1.2407, 0.80, 5.0), {}, (41, 81, 161), 2.0),
    # rupture, default moment_estimate = "midspan": the moment at the load point is
    # extrapolated (quadratic) from the three nearest connections.  The break comes within
    # 4 ms, while the flexural wave front near the load is still short: the three
    # connections (3 l apart) resolve it from N = 161 on (3 l = 0.19 m); at N = 81
    # dp_norm overshoots (41..1281: 0.04794 0.04495 0.04422 0.04429 0.04431 0.04431), so the
    # sequence starts at 161; the chain's O(l^2) and the extrapolation's O(l^3) errors mix
    # (measured p = 2.5)
    (RUPTURE, {}, (161, 321, 641), 2.5),
    # rupture with moment_estimate = "connections": M is sampled at connection centres, l/2
    # from the load point where the beam moment peaks with a kink, M_conn = M_mid (1 - l/L):
    # the break comes O(l) late -> first order
    (RUPTURE, {"moment_estimate": "connections"}, (41, 81, 161), 1.0),
]


@pytest.mark.parametrize("case, options, Ns, p_expected", REFINE,
                         ids=["stiffest", "longest", "rupture-midspan", "rupture-connections"])
def test_refinement_in_N(case, options, Ns, p_expected):
    # the explicit step (its dt error is far below the chain's: the order is the chain's);
    # the implicit step converges to the same limit (test_implicit_limit_is_the_explicit)
    dp = np.array([simulate(case, ModelParams(N=N, stepping="explicit", **options)).dp_norm
                   for N in Ns])
    d1, d2 = dp[1] - dp[0], dp[2] - dp[1]
    p = math.log2(abs(d1) / abs(d2))
    extrapolated = dp[2] + d2 / (2 ** p - 1)
    print(f"{case} {options}: dp_norm(N={Ns}) = {dp}, differences {d1:+.3e} {d2:+.3e}, "
          f"observed order p = {p:.2f}, extrapolated {extrapolated:.6f}")
    # monotonic convergence toward a limit: same sign, shrinking differences
    assert d1 * d2 > 0 and abs(d2) < abs(d1)
    # sane order: within about +-0.5 of the leading-error order (these N are not far into
    # the asymptotic range; measured 2.27, 2.04, 2.5 and 1.20)
    assert p_expected - 0.5 < p < p_expected + 0.6


@pytest.mark.parametrize("case", [c for c, *_ in REFINE[:3]],
                         ids=lambda c: f"{c.D_b}-{c.D_t}-{c.v_in}")
def test_refinement_in_dt(case):
    """Halving dt_safety at N = 81.  For the stiffest contact the step error is largest
    and is second order; elsewhere it is far below the chain's spatial error."""
    dp = np.array([simulate(case, ModelParams(dt_safety=s, stepping="explicit")).dp_norm
                   for s in (0.9, 0.45, 0.225)])
    d1, d2 = dp[1] - dp[0], dp[2] - dp[1]
    p = math.log2(abs(d1) / abs(d2)) if d2 else math.inf
    spatial = abs(simulate(case, ModelParams(N=161, stepping="explicit")).dp_norm - dp[0])
    print(f"{case}: dp_norm(dt_safety=0.9,0.45,0.225) = {dp}, differences {d1:+.2e} "
          f"{d2:+.2e}, p = {p:.2f}; N 81->161 moves it by {spatial:.2e}")
    # the step error is well below the chain's discretization error at the same N
    # (measured 12 %, 1.4 % and 0.08 % of it): refining N is what converges dp_norm
    assert abs(d1) < 0.25 * spatial
    if case == REFINE[0][0]:
        assert d1 * d2 > 0 and abs(d2) < abs(d1)
        assert 1.5 < p < 2.6          # leapfrog: second order (measured 2.02)


def test_rupture_outputs_are_taken_at_the_rupture_instant():
    """At rupture the step is cut at the interpolated instant: the block's energy change
    W_Ext must agree with v_out there (both come from the same instant), and the peak force
    must not run a step past it (a step of growth is ~0.4 % of F at 30 m/s)."""
    case = Case(1.24, 0.35, 30.0)
    p = ModelParams(max_R_D=7.0)
    r = simulate(case, p)
    assert r.status == "ruptured" and r.rupture_contact == 1
    m_b = p.rho_b * case.V_b
    assert r.W_Ext == pytest.approx(r.E_in - 0.5 * m_b * r.v_out ** 2, rel=1e-12)
    # the force at the rupture instant, from a series sampled at every step
    s = simulate(case, p, series_dt=1e-12).series
    t, F = s["t"], s["F"]
    F_at_rupture = np.interp(r.t_rupture, t, F)
    assert r.F_max == pytest.approx(max(F[t <= r.t_rupture].max(), F_at_rupture), rel=1e-9)


@pytest.mark.parametrize("case, options, Ns, p_expected", REFINE,
                         ids=["stiffest", "longest", "rupture-midspan", "rupture-connections"])
def test_implicit_limit_is_the_explicit(case, options, Ns, p_expected):
    """stepping = implicit converges, with N (its step going with the segments), to the
    uniform explicit chain's limit: the two differ less and less from level to level,
    and by at most 2e-5 at N = 641 (measured 4e-7 .. 1e-5 on these cases; the explicit
    chain's own distance from its limit there is 2e-6 .. 3e-4)."""
    gaps = []
    for N in (161, 321, 641):
        a = simulate(case, ModelParams(N=N, stepping="explicit", **options))
        b = simulate(case, ModelParams(N=N, stepping="implicit", **options))
        assert (a.status, a.n_contacts, a.group, a.zone) == (b.status, b.n_contacts,
                                                             b.group, b.zone)
        gaps.append(abs(a.dp_norm - b.dp_norm))
    print(f"{case} {options}: |implicit - explicit| at N = 161, 321, 641: {gaps}")
    assert gaps[2] < gaps[0] and gaps[2] < 2e-5


@pytest.mark.parametrize("case", [c for c, *_ in REFINE[:2]],
                         ids=lambda c: f"{c.D_b}-{c.D_t}-{c.v_in}")
def test_implicit_step_error_is_second_order(case):
    """stepping = implicit at N = 81: halving step_factor (3, 1.5, 0.75) shrinks the step
    error of dp_norm about fourfold where it is large, the stiffest contact (measured p =
    1.95; there it is not below the chain's error at this N: error control's levels, which
    halve the step with the segments, estimate the two together); for the longest contact
    it is at the 1e-6 level and no order shows."""
    dp = np.array([simulate(case, ModelParams(step_factor=f)).dp_norm
                   for f in (3.0, 1.5, 0.75)])
    d1, d2 = dp[1] - dp[0], dp[2] - dp[1]
    p = math.log2(abs(d1) / abs(d2))
    print(f"{case}: dp_norm(step_factor 3, 1.5, 0.75) = {dp}, p = {p:.2f}")
    if case == REFINE[0][0]:
        assert d1 * d2 > 0 and 1.5 < p < 2.6
    else:
        assert abs(d1) < 1e-5
