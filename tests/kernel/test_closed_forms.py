"""The kernel against the closed forms of docs/model.md section 9 (closed-form checks).

* static mid-span deflection with shear, from a quasi-static impact;
* natural frequencies of the symmetric modes n = 1, 3, 5 (Timoshenko, and the chain's own
  eigenvalues), from the free vibration after a short impact;
* Hertz impact of a sphere on a rigid, immovable stem: indentation, contact time, and the
  Crook restitution sqrt(5/7).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from kernel import Case, ModelParams
# single runs at the N asked: these tests are of the numerics, not of the error control
from kernel.run import simulate_once as simulate
from kernel.scene import contact_stiffness
from beam_measures import spectral_peaks

NU = 0.3
E = 9.2e9          # docs/model.md section 5 (parameters) defaults
RHO_T = 1200.0
L = 10.0


def section(D_t):
    return math.pi * D_t ** 2 / 4.0, math.pi * D_t ** 4 / 64.0


def static_flexibility(D_t, kappa, shear=True):
    """Mid-span deflection per unit load [m/N]: L^3/(48 E I) + L/(4 kappa G A)."""
    A, I = section(D_t)
    G = E / (2.0 * (1.0 + NU))
    return L ** 3 / (48.0 * E * I) + (L / (4.0 * kappa * G * A) if shear else 0.0)


def timoshenko_omega(n, D_t, kappa=0.9):
    """Angular frequency [rad/s] of mode n of the simply supported Timoshenko beam (shear
    and rotary inertia): lower root of the 2x2 determinant for w ~ sin(k x), psi ~ cos(k x),
    k = n pi / L."""
    A, I = section(D_t)
    G = E / (2.0 * (1.0 + NU))
    k = n * math.pi / L
    kGA = kappa * G * A
    a = RHO_T * A * RHO_T * I
    b = -(RHO_T * A * (E * I * k * k + kGA) + RHO_T * I * kGA * k * k)
    c = kGA * k * k * (E * I * k * k + kGA) - (kGA * k) ** 2
    w2 = (-b - math.sqrt(b * b - 4.0 * a * c)) / (2.0 * a)
    return math.sqrt(w2)


def euler_bernoulli_omega(n, D_t):
    A, I = section(D_t)
    return (n * math.pi / L) ** 2 * math.sqrt(E * I / (RHO_T * A))


# ---------------------------------------------------------------------------- static


@pytest.mark.parametrize("kappa", [0.9, 0.05])
def test_quasi_static_midspan_deflection(kappa):
    """w_mid / F of a very heavy, slow block equals P L^3/(48 E I) + P L/(4 kappa G A)."""
    D_t, D_b, N = 0.8, 1.0, 41
    flex = static_flexibility(D_t, kappa)
    # Block mass chosen so that block + stem spring oscillate 30x slower than the stem's
    # own fundamental mode: omega_sys = 1/sqrt(flex m_b) = omega_1 / 30.
    ratio = 30.0
    omega_1 = timoshenko_omega(1, D_t, kappa)
    m_b = ratio ** 2 / (flex * omega_1 ** 2)
    rho_b = m_b / (math.pi * D_b ** 3 / 6.0)
    t_half = math.pi * math.sqrt(flex * m_b)          # half period of the block on the stem
    p = ModelParams(N=N, bending="elastic", contact_unloading="hertz", beta=0.0,
                    kappa=kappa, rho_b=rho_b, t_max=3.0 * t_half + 0.5)
    r = simulate(Case(D_b=D_b, D_t=D_t, v_in=0.1), p, series_dt=1e-4)
    assert r.status == "ok" and r.n_contacts == 1
    assert r.t_c > 10 * 2 * math.pi / omega_1           # quasi-static: >> stem period
    s = r.series
    on = s["F"] > 0.0
    F, w = s["F"][on], s["w_mid"][on]
    slope = float(np.sum(F * w) / np.sum(F * F))       # w = flex F, through the origin
    ratio_closed = slope / flex
    ratio_eb = slope / static_flexibility(D_t, kappa, shear=False)
    shear_share = 1.0 - static_flexibility(D_t, kappa, shear=False) / flex
    print(f"kappa={kappa}: (w/F)/closed form = {ratio_closed:.6f}, "
          f"(w/F)/bending only = {ratio_eb:.5f}, shear share {shear_share:.4f}")
    # Tolerance 2e-3: (a) the chain samples the moment at connection centres, so its
    # bending flexibility is the midpoint rule of int m^2/EI: low by 1/(N-1)^2 = 6.3e-4
    # (the shear term is exact); (b) the stem's inertia under the slow motion adds
    # O((omega_sys/omega_1)^2) = 1.1e-3; (c) the free vibration left by the touch
    # (amplitude ~1/30 of the quasi-static one) is nearly uncorrelated with F.
    assert abs(ratio_closed - 1.0) < 2e-3
    # ... and the shear term is resolved: the bending-only formula is off by the shear
    # share (1.4 % at kappa = 0.9, 20 % at kappa = 0.05), far outside that tolerance.
    assert abs(ratio_eb - 1.0) > 2 * 2e-3


@pytest.mark.parametrize("estimate", ["midspan", "connections"])
def test_quasi_static_midspan_moment(estimate):
    """M_max of a quasi-static impact is the beam's P L / 4 under the load when the
    moment is extrapolated to mid-span (moment_estimate = midspan, the default), and the
    moment of the nearest connection centre, P (L - l) / 4, with 'connections'."""
    D_t, D_b, N = 0.8, 1.0, 41
    flex = static_flexibility(D_t, 0.9)
    ratio = 300.0                     # omega_sys = omega_1 / 300
    m_b = ratio ** 2 / (flex * timoshenko_omega(1, D_t) ** 2)
    t_half = math.pi * math.sqrt(flex * m_b)
    # default damping (beta = 4.1e-4 s, xi_1 = 1.1 %) kills the free vibration left by the
    # touch over the ~150 stem periods of the contact, so the peaks are quasi-static
    p = ModelParams(N=N, bending="elastic", contact_unloading="hertz", moment_estimate=estimate,
                    rho_b=m_b / (math.pi * D_b ** 3 / 6.0), t_max=3.0 * t_half + 0.5)
    r = simulate(Case(D_b=D_b, D_t=D_t, v_in=0.1), p)
    assert r.status == "ok" and r.n_contacts == 1
    ratio_M = r.M_max / (r.F_max * L / 4.0)
    print(f"{estimate}: M_max / (F_max L/4) = {ratio_M:.6f}, x_M_max = {r.x_M_max}")
    # Tolerance 1e-3: the static moment is piecewise linear, so the linear extrapolation
    # from the two nearest connections is exact for it; left are the inertia of the slow
    # motion, O((omega_sys/omega_1)^2) ~ 1e-5, and the damped ripple (< 1e-4).  The
    # connection-only value is low by exactly l/L = 1/(N-1) = 2.5 %.
    if estimate == "midspan":
        assert ratio_M == pytest.approx(1.0, abs=1e-3) and r.x_M_max == L / 2
    else:
        assert ratio_M == pytest.approx(1.0 - 1.0 / (N - 1), abs=1e-3)
        assert r.x_M_max == pytest.approx(L / 2 - L / (N - 1) / 2)


# ------------------------------------------------------------------------ frequencies


@pytest.mark.parametrize("stepping", ["explicit", "implicit_bending", "implicit"])
def test_odd_mode_frequencies(chain_reference, stepping):
    """Free vibration after a short light impact: peaks of w_mid(t) at the frequencies of
    modes 1, 3, 5 (Timoshenko closed form; chain eigenvalues through each time stepping's
    own dispersion)."""
    D_t, N = 0.8, 81
    # Light (4.2 kg), fast block: a ~2.5 ms contact, far shorter than the mode-5 period
    # (5.4 ms), so all three modes are excited; elastic, undamped, so they ring on.
    p = ModelParams(N=N, bending="elastic", beta=0.0, contact_unloading="hertz",
                    early_stop=False, t_max=2.0, rho_b=300.0, stepping=stepping)
    r = simulate(Case(D_b=0.3, D_t=D_t, v_in=10.0), p, series_dt=1e-4)
    assert r.n_contacts == 1 and r.status in ("ok", "unresolved")
    assert r.contacts[0, 1] < 5e-3
    s = r.series
    free = s["t"] > r.contacts[-1, 1]
    t, w = s["t"][free], s["w_mid"][free]
    assert t[-1] - t[0] > 1.9

    modes = np.array([1, 3, 5])
    om_timo = np.array([timoshenko_omega(n, D_t) for n in modes])
    om_eb = np.array([euler_bernoulli_omega(n, D_t) for n in modes])
    f_meas = spectral_peaks(t, w, om_timo / (2 * math.pi))
    om_meas = 2 * math.pi * f_meas

    # (1) The chain of docs/model.md section 2 (the stem chain), assembled independently,
    # integrated by the run's scheme: leapfrog shows a mode omega at (2/dt) asin(omega
    # dt/2); the implicit terms first lower it to that of the mass M + dt^2/4 K_implicit
    # (chain_reference.scheme_frequencies; for stepping = implicit that is Newmark's
    # average acceleration, (2/dt) atan(omega dt/2)).  The 2 s window spans 17 periods of
    # mode 1; the Hann-window peak estimate is then biased by < 1e-5 relative (leakage of
    # the other peaks, 16x zero padding).
    om_scheme = chain_reference.scheme_frequencies(D_t, p, r.dt, 3)
    err_chain = om_meas / om_scheme - 1.0

    # (2) Timoshenko closed form.  The lumped chain converges at second order; its
    # eigenvalues follow a relative error <= (k_n l)^2 / 24 (k_n = n pi / L), so allow
    # twice that, plus the time stepping's dispersion, (omega dt)^2/24 for leapfrog and at
    # most (omega dt)^2/12 with the implicit terms, and the peak estimate.
    l = L / (N - 1)
    disp = 24.0 if stepping == "explicit" else 12.0
    tol = (modes * math.pi / L * l) ** 2 / 12.0 + (om_timo * r.dt) ** 2 / disp + 1e-5
    err_timo = om_meas / om_timo - 1.0
    err_eb = om_meas / om_eb - 1.0
    for n, f, et, ee, ec, tl in zip(modes, f_meas, err_timo, err_eb, err_chain, tol):
        print(f"{stepping} mode {n}: {f:9.4f} Hz; vs Timoshenko {et:+.2e} (tol {tl:.1e}), "
              f"vs Euler-Bernoulli {ee:+.3%}, vs chain+scheme {ec:+.1e}")
    assert np.all(np.abs(err_chain) < 1e-5)
    assert np.all(np.abs(err_timo) < tol)
    # the stem is stubby enough that Euler-Bernoulli is rejected for every mode
    assert np.all(np.abs(err_eb) > tol)
    if stepping != "explicit":
        # the implicit terms' own dispersion is seen: the explicit map would miss mode 5
        om_leap = 2.0 / r.dt * np.arcsin(
            chain_reference.symmetric_frequencies(D_t, p, 3) * r.dt / 2.0)
        assert abs(om_meas[2] / om_leap[2] - 1.0) > 1e-4


# ------------------------------------------------------------------------- rigid stem

HERTZ_TIME = 2.0 * 0.4 * math.gamma(0.4) * math.gamma(0.5) / math.gamma(0.9)
"""t_c v_in / alpha_m of an elastic Hertz impact: 2 int_0^1 dx / sqrt(1 - x^2.5)
= (4/5) B(2/5, 1/2) = 2.9432 (docs/model.md rounds it to 2.943)."""


def rigid_stem_params(**kw):
    # rho_t and MOE scaled together by 1e6: the stem's wave speeds, hence its frequencies
    # and the step, are unchanged, while its mid-span moves 1e6 times less (w_mid_max /
    # alpha_max ~ 4e-6 below).  kappa G scales with MOE, so shear is stiff too.
    S = 1e6
    return ModelParams(**{"N": 41, "rho_t": 1200.0 * S, "MOE": 9.2e9 * S,
                          "bending": "elastic", "beta": 0.0, **kw})


def hand_contact_stiffness(D_b, D_t):
    R = 1.0 / (2.0 / D_b + 2.0 / D_t)
    E_R = 1.0 / ((1 - 0.3 ** 2) / 210e9 + (1 - 0.3 ** 2) / 160e6)
    return 4.0 / 3.0 * E_R * math.sqrt(R)


def test_hertz_constant_matches_model_md():
    assert round(HERTZ_TIME, 3) == 2.943


@pytest.mark.parametrize("stepping", ["explicit", "implicit"])
@pytest.mark.parametrize("unloading", ["hertz", "crook"])
def test_rigid_stem_hertz_impact(unloading, stepping):
    case = Case(D_b=0.8, D_t=0.6, v_in=10.0)
    # the implicit step resolves the contact with contact_steps (40) x (N - 1)/80 steps:
    # at N = 161, 80 (the explicit step at N = 41 takes ~250)
    p = rigid_stem_params(contact_unloading=unloading, stepping=stepping,
                          **({"N": 161} if stepping == "implicit" else {}))
    k_c = hand_contact_stiffness(case.D_b, case.D_t)
    assert contact_stiffness(case, p) == pytest.approx(k_c, rel=1e-12)
    m_b = 2800.0 * math.pi * case.D_b ** 3 / 6.0
    alpha_m = (5.0 * m_b * case.v_in ** 2 / (4.0 * k_c)) ** 0.4
    r = simulate(case, p)
    assert r.status == "ok" and r.n_contacts == 1
    stem_share = r.w_mid_max / r.alpha_max
    print(f"{unloading}: alpha_max/alpha_m - 1 = {r.alpha_max / alpha_m - 1:+.2e}, "
          f"t_c v/(2.9432 alpha_m) - 1 = {r.t_c * case.v_in / (HERTZ_TIME * alpha_m) - 1:+.2e}, "
          f"-v_out/v_in = {-r.v_out / case.v_in:.6f}, stem share {stem_share:.1e}")
    # Tolerance 1e-4: the stem's motion perturbs alpha by its share (~4e-6, checked), and
    # the step (dt / t_c ~ 4e-3, implicit 1.2e-2) errs by O((dt/t_c)^2) ~ 2e-5 on the peak
    # and on the interpolated separation instant.
    assert stem_share < 1e-5
    assert r.alpha_max == pytest.approx(alpha_m, rel=1e-4)
    if unloading == "hertz":
        assert r.t_c == pytest.approx(HERTZ_TIME * alpha_m / case.v_in, rel=1e-4)
        assert r.v_out == pytest.approx(-case.v_in, rel=1e-4)      # elastic: full rebound
        assert abs(r.W_Cont) < 1e-4 * r.E_in
    else:
        # Crook unloading returns 5/7 of the stored energy: rebound at sqrt(5/7) v_in
        assert r.v_out == pytest.approx(-math.sqrt(5.0 / 7.0) * case.v_in, rel=1e-4)
        assert r.W_Cont == pytest.approx(2.0 / 7.0 * r.E_in, rel=1e-4)
        # unloading along the steeper F_m (a/a_m)^2.5 takes longer than the Hertz return
        assert r.t_c > HERTZ_TIME * alpha_m / case.v_in * 1.01
