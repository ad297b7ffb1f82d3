"""The derived time step (docs/model.md section 6 (time integration and stopping)): stable by construction, and a step above
the real limit is caught as 'unstable' instead of producing numbers."""
from __future__ import annotations

import math
import re

import pytest

import kernel.scene
from kernel import Case, ModelParams
# single runs at the N asked: these tests are of the numerics, not of the error control
from kernel.run import simulate_once as simulate
from kernel.scene import build_scene
from kernel.stepsize import contact_tangent_bound

CASES = [Case(0.915, 0.575, 5.0), Case(0.575, 0.75, 5.0), Case(0.576, 0.80, 30.0)]
# the explicit step's bounds and its damping options (stepping = implicit: its own tests
# at the end)
EXPLICIT = ModelParams(stepping="explicit")


@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c.D_b}-{c.D_t}-{c.v_in}")
def test_step_bound_is_above_true_frequency(case, chain_reference):
    """omega_max used for dt bounds the true top frequency of the half chain + contact +
    block (dense eigenvalues of the docs/model.md chain at the stiffest bending slope and the
    contact's largest tangent), and costs little (the bound is within 10 % of it)."""
    p = EXPLICIT
    scene = build_scene(case, p)
    k_t = contact_tangent_bound(scene.k_c, scene.m_b, case.v_in, True)
    om = chain_reference.omega_max(case.D_t, p, half=True, k_bend=max(p.MOE, p.E_Unld),
                                   contact=(k_t, scene.m_b))
    print(f"{case}: omega bound {scene.omega_max:.1f}, true {om:.1f}, "
          f"ratio {scene.omega_max / om:.4f}")
    assert om <= scene.omega_max < 1.1 * om
    assert scene.dt == pytest.approx(p.dt_safety * 2.0 / scene.omega_max, rel=1e-12)


@pytest.mark.parametrize("N", [41, 81])
@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c.D_b}-{c.D_t}-{c.v_in}")
def test_explicit_damping_derived_step_is_stable(case, N):
    p = EXPLICIT.replace(N=N, damping="explicit")
    r = simulate(case, p)
    imp = simulate(case, EXPLICIT.replace(N=N))
    assert r.status == "ok", r.message
    # the lagged damping force shrinks the limit by sqrt(1 + xi^2) - xi, xi = beta w / 2:
    # about 1/10 at N = 41, 1/20 at N = 81
    xi = 0.5 * p.beta * build_scene(case, p).omega_max
    assert r.dt == pytest.approx(imp.dt * (math.sqrt(1 + xi * xi) - xi), rel=1e-12)
    assert r.dt < imp.dt / 5
    # a stable step keeps the residual at the O(dt^2) integration error: below the
    # implicit run's (its step is smaller) and below 1e-4 of E_in
    assert r.energy_residual < imp.energy_residual
    assert r.energy_residual < 1e-4


def _oversized_step(factor):
    """stable_dt that ignores dt_safety and returns ``factor`` times the limit."""
    original = kernel.scene.stable_dt

    def stable_dt(omega_max, dt_safety, beta, implicit):
        return factor * original(omega_max, 1.0, beta, implicit)
    return stable_dt


@pytest.mark.parametrize("damping", ["implicit", "explicit"])
def test_step_above_limit_is_detected(monkeypatch, chain_reference, damping):
    case = Case(0.915, 0.575, 5.0)
    p = EXPLICIT.replace(N=41, damping=damping, symmetry="full")
    monkeypatch.setattr(kernel.scene, "stable_dt", _oversized_step(1.3))
    scene = build_scene(case, p)
    # the step really is above the stability limit: 2/omega of the chain's top mode alone
    # (elastic slope, no contact; contact only raises omega) is below it, and for the
    # lagged damping so is its limit (2/omega)(sqrt(1+xi^2)-xi)
    om = chain_reference.omega_max(case.D_t, p, half=False, k_bend=p.MOE)
    limit = 2.0 / om
    if damping == "explicit":
        xi = 0.5 * p.beta * om
        limit *= math.sqrt(1 + xi * xi) - xi
    assert scene.dt > 1.1 * limit
    r = simulate(case, p)
    print(f"{damping}: dt / true limit = {scene.dt / limit:.3f}; {r.status}: {r.message}")
    assert r.status == "unstable"
    assert r.group is None
    assert "unstable" in r.message
    assert re.search(r"\b(nan|inf)\b", r.message, re.IGNORECASE) is None   # finite numbers
    assert math.isfinite(r.t_end) and r.t_end < 0.1
    assert math.isfinite(r.energy_residual) and r.energy_residual > p.residual_limit
    # caught when the residual first crosses the limit, not after a blow-up
    assert r.energy_residual < 10 * p.residual_limit


def test_unpatched_step_is_stable_control():
    """The same run without the patch (the control of the test above)."""
    for damping in ("implicit", "explicit"):
        r = simulate(Case(0.915, 0.575, 5.0), EXPLICIT.replace(N=41, damping=damping,
                                                                symmetry="full"))
        assert r.status == "ok" and r.energy_residual < 1e-4


OUTPUTS = ("dp_norm", "t_c", "F_max", "M_max")


@pytest.mark.parametrize("case", CASES + [Case(1.175, 0.60, 5.0)],
                         ids=lambda c: f"{c.D_b}-{c.D_t}-{c.v_in}")
def test_centred_damping_equals_lagged_damping(case):
    """Centred (implicit) damping at the undamped step against the lagged (explicit) one at
    its ~20x smaller step: the same impact."""
    imp = simulate(case, EXPLICIT)
    exp = simulate(case, EXPLICIT.replace(damping="explicit"))
    assert exp.dt < imp.dt / 15
    assert (imp.status, imp.n_contacts, imp.group, imp.zone) == \
        (exp.status, exp.n_contacts, exp.group, exp.zone)
    diffs = {k: imp.values[k] / exp.values[k] - 1.0 for k in OUTPUTS}
    print(f"{case}: relative differences " + ", ".join(f"{k} {v:+.1e}" for k, v in
                                                       diffs.items()))
    # rtol 1e-4.  The two runs differ by their own discretization errors: the centred run's
    # is O(dt^2), and halving its step moves these outputs by <= 1e-5 relative (its energy
    # residual, 3e-6..4.5e-5, measures the same); the lagged damping force is only first
    # order, and halving the explicit step moves them by <= 3e-6 (see the rupture test).
    # 1e-4 leaves a margin of 10 over both, while the outputs do see the damping: a 5 %
    # change of beta moves dp_norm by ~1e-3.
    for k, v in diffs.items():
        assert abs(v) < 1e-4, k


def test_centred_damping_equals_lagged_damping_at_rupture():
    case = Case(1.24, 0.35, 30.0)
    imp = simulate(case, EXPLICIT, series_dt=1e-12)           # series at every step
    exp = simulate(case, EXPLICIT.replace(damping="explicit"))
    exp_half = simulate(case, EXPLICIT.replace(damping="explicit", dt_safety=0.45))
    assert imp.status == exp.status == exp_half.status == "ruptured"
    for k in ("t_c", "M_max"):
        assert imp.values[k] == pytest.approx(exp.values[k], rel=1e-4), k
    # dp_norm = 1 - v_out/v_in is small here (0.05): compare it in units of v_in
    assert imp.dp_norm == pytest.approx(exp.dp_norm, abs=1e-4)
    # the gap is the lagged damping's first-order error: it halves with the explicit step
    # (measured 6.3e-6 -> 3.3e-6), while the centred run's own step error is 1.2e-7
    gap, gap_half = abs(imp.dp_norm - exp.dp_norm), abs(imp.dp_norm - exp_half.dp_norm)
    print(f"rupture: |dp_norm(centred) - dp_norm(lagged)| = {gap:.2e} at the lagged "
          f"step, {gap_half:.2e} at half of it")
    assert 0.3 < gap_half / gap < 0.7
    # F_max is the force at the step that detected the break, up to one step after the
    # interpolated rupture instant: the runs may differ by one step of force growth
    F = imp.series["F"]
    one_step = F[-1] - F[-2]
    print(f"rupture: F_max {imp.F_max:.6g} vs {exp.F_max:.6g}, one step of growth "
          f"{one_step:.3g} N")
    assert abs(imp.F_max - exp.F_max) <= one_step


# ------------------------------------------------------------ stepping = implicit

def _shear_step(case, p):
    """The stable step of the chain's shear alone (no bending in the bound): the
    implicit_bending step, at the same dt_safety."""
    return build_scene(case, p.replace(stepping="implicit_bending", step_factor=3.0,
                                       contact_steps=40.0)).dt


@pytest.mark.parametrize("N", [81, 321])
@pytest.mark.parametrize("case", CASES, ids=lambda c: f"{c.D_b}-{c.D_t}-{c.v_in}")
def test_implicit_step_is_the_factor_times_the_shear_step(case, N):
    """On the grid's blocks the implicit step is step_factor x the shear-bounded step, so
    it goes with the segment length (error control's levels halve it with them)."""
    p = ModelParams(N=N)
    assert p.stepping == "implicit"
    dt = build_scene(case, p).dt
    assert dt == pytest.approx(p.step_factor * _shear_step(case, p), rel=1e-12)
    assert dt > 4 * build_scene(case, EXPLICIT.replace(N=N)).dt


def test_implicit_step_resolves_a_short_contact():
    """A light fast block (a 2.5 ms contact): contact_steps bounds the step, t_H / 40 at
    N = 81 and half that at 161 (still in proportion to the segments)."""
    from kernel.contact import hertz_contact_time
    case = Case(0.3, 0.8, 10.0)
    for N, share in ((81, 1.0), (161, 0.5)):
        p = ModelParams(N=N, rho_b=300.0)
        sc = build_scene(case, p)
        t_H = hertz_contact_time(sc.k_c, sc.m_b, case.v_in)
        assert sc.dt == pytest.approx(t_H / p.contact_steps * share, rel=1e-12)
        assert sc.dt < p.step_factor * _shear_step(case, p)


def test_implicit_step_far_beyond_accuracy_is_caught():
    """With the accuracy bounds lifted (step_factor 100, contact_steps 0.1) the step is the
    contact spring's stability limit, 37x the explicit step: the contact is then resolved by
    a handful of steps, and the energy balance says so (status unstable, residual above
    residual_limit, finite numbers), never a silent dp_norm."""
    case = Case(0.576, 0.80, 30.0)
    p = ModelParams(N=81, step_factor=100.0, contact_steps=0.1, dp_tolerance=0.0)
    sc = build_scene(case, p)
    assert sc.dt == pytest.approx(p.dt_safety * 2.0 / sc.omega_max, rel=1e-12)
    assert sc.dt > 20 * build_scene(case, EXPLICIT.replace(N=81)).dt
    r = simulate(case, p)
    print(f"dt {sc.dt:.3g} s: {r.status}, residual {r.energy_residual:.2e}: {r.message}")
    assert r.status == "unstable" and r.energy_residual > p.residual_limit
    assert math.isfinite(r.energy_residual) and "unstable" in r.message
    # the default bounds keep that case's residual far below the limit
    assert simulate(case, p.replace(step_factor=3.0, contact_steps=40.0)).energy_residual \
        < 0.25 * p.residual_limit


@pytest.mark.parametrize("kw, fragment", [
    (dict(damping="explicit"), "stepping=implicit with damping=explicit"),
    (dict(stepping="explicit", step_factor=2.0), "step_factor=2.0 with stepping=explicit"),
    (dict(stepping="implicit_bending", contact_steps=10.0), "contact_steps=10.0 with"),
    (dict(step_factor=0.0), "step_factor=0.0: must be > 0"),
    (dict(contact_steps=-1.0), "contact_steps=-1.0: must be > 0"),
])
def test_bad_stepping_options_refused(kw, fragment):
    from kernel import ParameterError
    with pytest.raises(ParameterError, match=re.escape(fragment)):
        ModelParams(**kw)
