"""A decayed stem (docs/model.md section 13 (service life)): a sound core inside a decayed shell.

* with the defaults every scene is the undecayed one bit for bit (the inputs the 605acad
  kernel built for its 26 reference cases, tests/data/kernel_reference.npz);
* the chain's arrays use D_core for stiffness and thresholds, the whole section (shell at
  its own density) for masses, and the outer surface for the contact;
* closed forms with D_core against the kernel: static mid-span deflection, first
  frequency (Timoshenko with the core's stiffness and the whole section's inertia), M_Rupt;
* the energy balance closes with a decayed shell; the hard cases stay finite;
* a decay that leaves no core is refused, for the kernel and as one line, exit 2.
"""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from kernel import Case, ModelParams, ParameterError
from kernel import layout as Y
# single runs at the N asked: these tests are of the numerics, not of the error control
from kernel.run import simulate_once as simulate
from kernel.scene import build_scene, build_stem, contact_stiffness
from beam_measures import contact_slope, spectral_peaks
from legacy_inputs import to_legacy          # tests/: the stored scalar inputs' order

ROOT = Path(__file__).resolve().parents[2]
REFERENCE = ROOT / "tests" / "data" / "kernel_reference.npz"
E, NU, RHO_T, L = 9.2e9, 0.3, 1200.0, 10.0


def assert_sane(r, residual=1e-4):
    """Finite outputs, a decided case, a small energy residual (the hard cases' check; a
    run whose free stem went on on a coarser chain adds that chain's start, up to 1e-3
    measured: free_stem.py)."""
    if r.status == "ok" and r.params.free_chain_N(r.N) < r.N:
        residual = max(residual, 1.5e-3)
    assert r.status in ("ok", "ruptured"), r.message
    ruptured = r.status == "ruptured"
    for name, v in r.values.items():
        if name in ("t_rupture", "x_rupture") and not ruptured or name == "dp_norm_error":
            assert math.isnan(v), name
        else:
            assert math.isfinite(v), name
    assert r.F_max > 0 and r.alpha_max > 0 and r.w_mid_max > 0 and r.t_c > 0
    assert 0 < r.M_max <= r.M_Rupt
    assert r.energy_residual < residual
    assert np.all(np.isfinite(r.contacts[:, :5]))


def _reference_cases():
    """(name, case, options, series_dt) of the reference set, read from its maker."""
    ns: dict = {}
    src = (ROOT / "tests" / "data" / "make_kernel_reference.py").read_text()
    exec(src.split("\ndef run(")[0], ns)         # the case table and base parameters only
    return ns["P"], ns["CASES"]


def test_default_scenes_equal_the_undecayed_reference_bit_for_bit():
    """Defaults (no decay) give exactly the loop inputs the 605acad kernel built."""
    ref = np.load(REFERENCE)
    base, cases = _reference_cases()
    assert len(cases) == 26
    for name, D_b, D_t, v_in, opts, series_dt in cases:
        sc = build_scene(Case(D_b, D_t, v_in), base.replace(stepping="explicit", **opts),
                         series_dt)
        conn, node, s = ref[f"{name}/conn"], ref[f"{name}/node"], ref[f"{name}/sc"]
        assert np.array_equal(sc.stem.conn[:conn.shape[0]], conn), name
        assert np.array_equal(sc.stem.node[:node.shape[0]], node), name
        assert np.array_equal(to_legacy(sc.inputs), s), name


def test_years_before_the_lag_are_the_undecayed_stem():
    p0 = ModelParams()
    p = ModelParams(years=3.0, decay_rate=0.01, decay_lag=5.0)
    assert p.decay_d == 0.0
    a, b = build_stem(0.5, p0), build_stem(0.5, p)
    assert np.array_equal(a.conn, b.conn) and np.array_equal(a.node, b.node)
    # past the lag the shell grows at decay_rate
    assert ModelParams(years=12.0, decay_rate=0.01, decay_lag=5.0).decay_d == \
        pytest.approx(0.07, rel=1e-12)


def test_decayed_arrays_use_the_core_for_stiffness_and_the_whole_section_for_mass():
    D_t, d, rho_s, E_s = 0.6, 0.08, 500.0, 40e6
    p = ModelParams(decay_depth=d, rho_decayed=rho_s, E_R2_decayed=E_s, N=41)
    stem = build_stem(D_t, p)
    Dc = D_t - 2 * d
    A_c, I_c = math.pi * Dc ** 2 / 4, math.pi * Dc ** 4 / 64
    A, I = math.pi * D_t ** 2 / 4, math.pi * D_t ** 4 / 64
    l = stem.conn[Y.C_L]
    G = E / (2 * (1 + NU))
    np.testing.assert_allclose(stem.conn[Y.C_KE], E * I_c / l, rtol=1e-14)
    np.testing.assert_allclose(stem.conn[Y.C_KS], 0.9 * G * A_c / l, rtol=1e-14)
    np.testing.assert_allclose(stem.conn[Y.C_KNL], p.E_NL * I_c / l, rtol=1e-14)
    assert stem.M_Rupt == pytest.approx(p.sigma_Rupt * math.pi * Dc ** 3 / 32, rel=1e-14)
    assert stem.M_Elast == pytest.approx(p.sigma_Elast * math.pi * Dc ** 3 / 32, rel=1e-14)
    # a half chain: the masses sum to half the stem's, shell at rho_s
    m_len = RHO_T * A_c + rho_s * (A - A_c)
    j_len = RHO_T * I_c + rho_s * (I - I_c)
    assert stem.node[Y.N_M].sum() == pytest.approx(m_len * L / 2, rel=1e-12)
    assert stem.node[Y.N_J].sum() == pytest.approx(j_len * L / 2, rel=1e-12)
    # the block meets the outer surface (radius D_t/2) and the shell's modulus
    case = Case(0.8, D_t, 10.0)
    R = 1.0 / (2.0 / 0.8 + 2.0 / D_t)
    E_R = 1.0 / ((1 - 0.3 ** 2) / 210e9 + (1 - 0.3 ** 2) / E_s)
    assert contact_stiffness(case, p) == pytest.approx(4 / 3 * E_R * math.sqrt(R), rel=1e-14)
    # rho_decayed = 0 means 0.7 rho_t; E_R2_decayed = 0 means E_R2
    q = ModelParams(decay_depth=d, N=41)
    assert build_stem(D_t, q).node[Y.N_M].sum() == pytest.approx(
        (RHO_T * A_c + 0.7 * RHO_T * (A - A_c)) * L / 2, rel=1e-12)
    assert contact_stiffness(case, q) == contact_stiffness(case, ModelParams())


# ---------------------------------------------------------------- closed forms with D_core


def _flexibility(D_core, kappa=0.9, shear=True):
    A, I = math.pi * D_core ** 2 / 4, math.pi * D_core ** 4 / 64
    G = E / (2 * (1 + NU))
    return L ** 3 / (48 * E * I) + (L / (4 * kappa * G * A) if shear else 0.0)


def _timoshenko_omega1(D_t, D_core, rho_s, kappa=0.9):
    """Mode 1 of the simply supported Timoshenko beam with the core's stiffness and the
    whole section's mass and rotary inertia per length."""
    A, I = math.pi * D_t ** 2 / 4, math.pi * D_t ** 4 / 64
    A_c, I_c = math.pi * D_core ** 2 / 4, math.pi * D_core ** 4 / 64
    m = RHO_T * A_c + rho_s * (A - A_c)
    J = RHO_T * I_c + rho_s * (I - I_c)
    kGA = kappa * E / (2 * (1 + NU)) * A_c
    EI = E * I_c
    k = math.pi / L
    a = m * J
    b = -(m * (EI * k * k + kGA) + J * kGA * k * k)
    c = kGA * k * k * (EI * k * k + kGA) - (kGA * k) ** 2
    return math.sqrt((-b - math.sqrt(b * b - 4 * a * c)) / (2 * a))


def test_quasi_static_deflection_uses_the_core():
    """w_mid / F of a heavy slow block is L^3/(48 E I_core) + L/(4 kappa G A_core)."""
    D_t, d, D_b, N = 0.8, 0.1, 1.0, 41
    Dc = D_t - 2 * d
    flex = _flexibility(Dc)
    omega_1 = _timoshenko_omega1(D_t, Dc, 0.7 * RHO_T)
    # 60x slower than the stem's mode 1, and the default damping: the vibration the touch
    # leaves on the heavier-for-its-stiffness decayed stem is then gone (at 30x and no
    # damping it still biases the slope by -4e-3)
    m_b = 60.0 ** 2 / (flex * omega_1 ** 2)
    t_half = math.pi * math.sqrt(flex * m_b)
    p = ModelParams(N=N, bending="elastic", contact_unloading="hertz",
                    decay_depth=d, rho_b=m_b / (math.pi * D_b ** 3 / 6),
                    t_max=3 * t_half + 0.5)
    r = simulate(Case(D_b=D_b, D_t=D_t, v_in=0.1), p, series_dt=1e-4)
    assert r.status == "ok" and r.n_contacts == 1
    ratio = contact_slope(r.series) / flex
    print(f"(w/F) / closed form with D_core = {ratio:.6f}")
    # the tolerance of tests/test_closed_forms.py (midpoint rule, slow-motion inertia)
    assert abs(ratio - 1.0) < 2e-3
    # the whole section would be 3.2x stiffer: far outside it
    assert abs(contact_slope(r.series) / _flexibility(D_t) - 1.0) > 1.0


def test_first_frequency_uses_core_stiffness_and_whole_section_inertia():
    """Free vibration after a short light impact rings at the Timoshenko mode 1 of the
    core's stiffness with the whole section's (shell-at-rho_decayed) inertia."""
    D_t, d, rho_s, N = 0.8, 0.15, 500.0, 81
    Dc = D_t - 2 * d
    p = ModelParams(N=N, bending="elastic", beta=0.0, contact_unloading="hertz",
                    early_stop=False, t_max=2.0, rho_b=300.0, decay_depth=d,
                    rho_decayed=rho_s)
    r = simulate(Case(D_b=0.3, D_t=D_t, v_in=10.0), p, series_dt=1e-4)
    assert r.n_contacts == 1
    free = r.series["t"] > r.contacts[-1, 1]
    om_closed = _timoshenko_omega1(D_t, Dc, rho_s)
    om = 2 * math.pi * spectral_peaks(r.series["t"][free], r.series["w_mid"][free],
                                      [om_closed / (2 * math.pi)])[0]
    l = L / (N - 1)
    tol = (math.pi / L * l) ** 2 / 12 + (om_closed * r.dt) ** 2 / 24 + 1e-5
    err = om / om_closed - 1
    # without the shell's mass the core would ring 28 % higher (measured: 22 % below it)
    err_no_shell = om / _timoshenko_omega1(D_t, Dc, 0.0) - 1
    print(f"mode 1: {om:.4f} rad/s; vs closed form {err:+.2e} (tol {tol:.1e}); "
          f"vs core without shell mass {err_no_shell:+.2%}")
    assert abs(err) < tol
    assert abs(err_no_shell) > 10 * tol


def test_rupture_moment_is_the_cores():
    """A decayed stem breaks at M_Rupt = sigma_Rupt pi D_core^3 / 32, under an impact the
    sound stem of the same diameter holds."""
    D_t, d = 0.5, 0.15
    case = Case(D_b=0.8, D_t=D_t, v_in=10.0)
    p = ModelParams(decay_depth=d, N=81)
    r = simulate(case, p)
    M_R = p.sigma_Rupt * math.pi * (D_t - 2 * d) ** 3 / 32
    assert r.status == "ruptured" and r.M_Rupt == pytest.approx(M_R, rel=1e-14)
    assert r.M_max == r.M_Rupt
    r0 = simulate(case, ModelParams(N=81))
    assert r0.status == "ok" and r0.M_max > M_R      # it carries more than the core could
    assert r0.M_Rupt == pytest.approx(p.sigma_Rupt * math.pi * D_t ** 3 / 32, rel=1e-14)


# -------------------------------------------------------------- energy and hard cases

DECAYED = ModelParams(decay_depth=0.08, rho_decayed=600.0, E_R2_decayed=60e6)


@pytest.mark.parametrize("stepping, knob, values, bound", [
    ("explicit", "dt_safety", (0.8, 0.4, 0.2), 2e-6),
    # the implicit step is about 5x the explicit one at N = 41 (measured 2.4e-5, 3.5e-5)
    ("implicit", "step_factor", (3.0, 1.5, 0.75), 5e-5)], ids=["explicit", "implicit"])
@pytest.mark.parametrize("unloading", ["hertz", "crook"])
def test_energy_residual_second_order_with_a_decayed_shell(unloading, stepping, knob, values,
                                                           bound):
    """beta = 0, elastic bending: residual(dt) ~ dt^2 on a decayed stem (0.915/0.575)."""
    res, dts = [], []
    for s in values:
        r = simulate(Case(0.915, 0.575, 5.0),
                     DECAYED.replace(N=41, bending="elastic", beta=0.0, stepping=stepping,
                                     contact_unloading=unloading, **{knob: s}))
        assert r.status == "ok"
        res.append(r.energy_residual)
        dts.append(r.dt)
    order = np.log(np.array(res[:-1]) / res[1:]) / np.log(np.array(dts[:-1]) / dts[1:])
    print(f"{unloading}: residuals {res}, orders {order}")
    assert np.all((order > 1.8) & (order < 2.2)) and res[-1] < bound


@pytest.mark.parametrize("case", [Case(0.575, 0.75, 5.0), Case(0.915, 0.575, 5.0),
                                  Case(1.175, 0.60, 5.0)], ids=str)
def test_default_residual_small_with_a_decayed_shell(case):
    # the integration's residual, on one chain (see test_energy.test_default_residual_small:
    # the implicit step's bound; measured 4.2e-5 .. 3.2e-4)
    r = simulate(case, DECAYED.replace(free_stem_nodes=0))
    assert r.status in ("ok", "ruptured")
    assert 0.0 < r.energy_residual < 1e-3
    # every reported term closes the balance, to within the reported residual
    v = r.values
    closing = v["W_Int"] + v["W_Cont"] + v["dE_k_stem"] + v["W_Damp"] + v["W_Supp"]
    assert abs(v["W_Ext"] - closing) / v["E_in"] <= v["energy_residual"] + 1e-12


@pytest.mark.parametrize("case,options", [
    (Case(1.24, 0.35, 30.0), {"max_R_D": 6.5}),     # breaks in the first contact
    (Case(0.576, 0.80, 30.0), {}),                  # the stiffest contact
    (Case(0.8, 0.2, 10.0), {}),                     # R_D = 4 exactly
    (Case(1.2407009817988, 0.80, 5.0), {}),         # the longest contacts
], ids=["rupture", "stiffest", "rd4", "longest"])
def test_hard_cases_stay_finite_with_a_decayed_shell(case, options):
    d = 0.3 * case.D_t / 2                          # 30 % of the radius decayed
    # on one chain: the dt^2 check below is of the integration's residual (a free stem on a
    # coarser chain adds the hand-over's start, which no step size removes)
    p = ModelParams(decay_depth=d, free_stem_nodes=0, **options)
    r = simulate(case, p)
    # The softer core lets the derived step grow (stiffest, explicit step: 6.8e-5 s against
    # 3.8e-5 s undecayed) while the contact stays as stiff, so the O((omega dt)^2) residual
    # of the stiffest contact rises to 1.3e-4 of E_in (4.5e-5 undecayed), 1.8e-3 with the
    # implicit step (the default, about 3x longer still); it is still the integration
    # error: halving the step divides it by ~4 (checked below).
    assert_sane(r, residual=2.5e-3)
    if r.energy_residual > 1e-4:
        finer = simulate(case, p.replace(step_factor=p.step_factor / 2))
        assert finer.energy_residual < r.energy_residual / 3
    assert r.M_Rupt == pytest.approx(
        72.7e6 * math.pi * (case.D_t - 2 * d) ** 3 / 32, rel=1e-14)


# ------------------------------------------------------------------- no core left


def test_no_core_is_refused_by_the_kernel():
    with pytest.raises(ParameterError, match="no sound core"):
        build_stem(0.4, ModelParams(decay_depth=0.2))
    with pytest.raises(ParameterError, match="no sound core"):
        simulate(Case(0.6, 0.4, 5.0), ModelParams(years=30.0, decay_rate=0.01))
    build_stem(0.4, ModelParams(decay_depth=0.199))          # a thin core is a core


@pytest.mark.parametrize("sets", [["decay_depth=0.25"],
                                  ["years=40", "decay_rate=0.01", "decay_lag=10"]])
def test_no_core_is_one_line_exit_2(sets):
    cmd = [sys.executable, "-m", "sweep", "case", "--D_b", "0.6", "--D_t", "0.5",
           "--v_in", "5"]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "no sound core" in lines[0], r.stderr
    assert r.stdout == ""


@pytest.mark.parametrize("sets,message", [
    ({"decay_depth": -0.01}, "decay_depth"),
    ({"rho_decayed": -1.0}, "rho_decayed"),
    ({"decay_depth": 0.01, "decay_rate": 0.01}, "both given"),
])
def test_bad_decay_options_refused(sets, message):
    with pytest.raises(ParameterError, match=message):
        ModelParams(**sets)
