"""Invariants of the kernel over the whole input range (hypothesis), beyond the study's
Table 1: D_t 0.1-1.2 m, D_b 0.3-2 m, v_in 0.5-60 m/s, any D_b/D_t.

Every tolerance below follows from the scheme (kernel/integrate.py), so that an invariant
holds for every example hypothesis may draw, not only for the ones a given hypothesis
version draws: a quantity that is a sum of squares or an exact discrete identity gets
rounding only; a quantity that carries quadrature error gets that error's bound.

Example counts: ``STEMSWEEP_PROPERTY_SCALE=K`` multiplies them by K and draws random
examples (not derandomized); the default (K = 1) is derandomized, so one install repeats
its own draws.  The deep run (docs/install.md, "Reproducible installs") uses K = 25.
"""
import math
import os

import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from kernel import Case, ModelParams
# single runs at the N asked: these tests are of the numerics, not of the error control
from kernel.run import simulate_once as simulate
from kernel.layout import KERNEL_STATUSES

# every D_b/D_t of the ranges (up to 20) is allowed here
PARAMS = ModelParams(max_R_D=25.0)
# A stability check, not an accuracy claim: the balance residual of a stable run falls as
# dt^2 (measured <= 3e-5 on the default grid, the target is 1e-4); an unstable or
# inconsistent term makes it grow to O(1).  1e-3 separates the two with a factor >= 10 for
# the explicit step.  The implicit one (the default) is about 5x longer at N = 81 and
# resolves the shortest contacts with contact_steps = 40 steps (the explicit one with
# 100-250): its residual is larger where the contact is shortest (2.1e-3 measured for a
# 0.3 m block at 60 m/s on a 1.2 m stem), so 5e-3, still a factor of 2 below the 1e-2 that
# declares a run unstable and far from the O(1) of one.
RESIDUAL_BOUND = 5e-3 if PARAMS.stepping == "implicit" else 1e-3
# rounding of sums over ~1e5 steps of terms of size E_in: well above 1e5 * 2.2e-16
ROUNDING = 1e-9

SCALE = int(os.environ.get("STEMSWEEP_PROPERTY_SCALE", "1"))


def property_settings(examples: int, **kw):
    """``examples`` x STEMSWEEP_PROPERTY_SCALE examples; derandomized only at scale 1."""
    return settings(max_examples=examples * SCALE, deadline=None, derandomize=SCALE == 1,
                    suppress_health_check=[HealthCheck.too_slow], **kw)


cases = st.builds(
    Case,
    D_b=st.floats(0.3, 2.0, allow_nan=False),
    D_t=st.floats(0.1, 1.2, allow_nan=False),
    v_in=st.floats(0.5, 60.0, allow_nan=False),
)

# Trapezoidal contact work, W_Cont = sum (F_{n-1} + F_n)/2 (alpha_n - alpha_{n-1}).  On a
# smooth branch the error of one step is |d alpha|^3 |F''| / 12; both branches have
# |F''| <= 3.75 F / alpha^2 (Hertz k alpha^1.5: 0.75 F/alpha^2; Crook F_m (alpha/alpha_m)^2.5:
# 3.75 F/alpha^2), so a monotone pass from 0 to a peak (F_p, alpha_p) errs by at most
# |d alpha|^2 / 12 * 3.75 * integral(F/alpha^2) <= |d alpha|^2 * 0.625 F_p / alpha_p (the
# integral is 2 F_p/alpha_p on the Hertz branch, 2/3 F_p/alpha_p on the Crook one).  A
# reload past the stored maximum (contact_memory=keep) adds a kink, |d alpha|^2/8 * the
# jump of F' (F_m/alpha_m).  F_p/alpha_p <= F_max/alpha_max (F/alpha grows along the
# loading curve, the others lie below it).  Per step |d alpha| = dt |v_b - v_mid| with
# |v_b| <= v_in, and the mid-span, pushed by the block, at most as fast again (a light
# mid-span thrown ahead rebounds at up to 2 v_in): |d alpha| <= 2 v_in dt.  Per contact two
# passes and a kink: 1.4 |d alpha|^2 F_max/alpha_max; CONTACT_PASSES allows ten passes
# per contact (the stem's vibration can load and unload it more than once inside a
# contact).  Exact contact work is >= 0 after a contact (Hertz returns all it stored,
# Crook less), so the computed one is >= -contact_quadrature_bound.
CONTACT_PASSES = 10


def contact_quadrature_bound(r) -> float:
    """Bound [J] on the quadrature error of W_Cont over the run (see above)."""
    v = r.values
    if not v["alpha_max"] > 0:
        return 0.0
    d_alpha = 2.0 * r.case.v_in * v["dt"]
    return r.n_contacts * CONTACT_PASSES * 0.7 * d_alpha ** 2 * v["F_max"] / v["alpha_max"]


def plastic_gain_bound(r) -> float:
    """Bound [J] on the energy docs/model.md's bending law can give back beyond what it stored:
    with E_Unld < MOE, unloading along the softer k_Unld returns
    M_E^2 (1/k_Unld - 1/k_Elast) / 2 more than the elastic loading stored, at most once per
    side and connection (docs/model.md, 'Limits')."""
    p = r.params
    I = math.pi * r.case.D_t ** 4 / 64
    l = p.L / (p.N - 1)
    per_side = 0.5 * r.values["M_Elast"] ** 2 * l / I * max(0.0, 1 / p.E_Unld - 1 / p.MOE)
    return 2 * (p.N - 1) * per_side


def check_invariants(r):
    v = r.values
    E_in = v["E_in"]
    rnd = ROUNDING * E_in
    assert r.status in KERNEL_STATUSES
    assert r.status != "unstable", r.message
    # outputs that always exist are finite
    for name in ("t_c", "v_out", "dp_norm", "F_max", "alpha_max", "M_max", "w_mid_max",
                 "energy_residual", "E_in", "W_Ext", "W_Int", "W_Cont", "dE_k_stem", "W_Damp",
                 "E_strain_rec", "W_plastic", "t_end", "dt", "M_Elast", "M_Rupt"):
        assert math.isfinite(v[name]), (name, v[name])
    assert v["energy_residual"] <= RESIDUAL_BOUND, v["energy_residual"]
    cont = contact_quadrature_bound(r)
    gain = plastic_gain_bound(r)
    # Sums of squares, exact up to rounding: the stem's kinetic energy (centred
    # velocities) and the recoverable strain energy sum M^2/(2k) + k_s s^2/2.
    assert v["dE_k_stem"] >= -rnd
    assert v["E_strain_rec"] >= -rnd
    # Centred damping work: with u_k the relative rotation rate of step k, the trapezoidal
    # sum is (h c/4) [sum (u_k + u_{k+1})^2 + u_{T-1}^2 + u_{T-1} u_T] >= 0 unless the rate
    # reverses and grows within the last step (u_T < -u_{T-1}), which only the Nyquist mode
    # of an unstable run does (caught above by the residual): rounding only.
    assert v["W_Damp"] >= -rnd
    # The block's velocity only decreases (F >= 0, v -= h F/m_b): v_out <= v_in exactly.
    assert v["dp_norm"] >= -ROUNDING
    # It cannot leave faster than v_in beyond what the balance allows: W_Ext = W_Int +
    # W_Cont + dE_k_stem + W_Damp up to energy_residual E_in, each term >= its bound above,
    # so W_Ext >= -(gain + cont + residual E_in) = -g E_in and dp_norm <= 1 + sqrt(1 + g).
    g = (gain + cont) / E_in + v["energy_residual"] + ROUNDING
    assert v["W_Ext"] >= -g * E_in, (v["W_Ext"], g * E_in)
    assert v["dp_norm"] <= 1.0 + math.sqrt(1.0 + g), (v["dp_norm"], g)
    # W_bend and W_shear are exact on the linear branches of their laws (trapezoid of a
    # linear M(phi) is exact, the shear work telescopes); a step across a kink of the
    # bending law errs by |dphi|^2 |dk|/8, which the balance residual holds.
    assert v["W_plastic"] >= -gain - v["energy_residual"] * E_in - rnd, (v["W_plastic"], gain)
    if r.status != "ruptured":
        assert v["W_Cont"] >= -cont - rnd, (v["W_Cont"], cont)
    assert r.n_contacts >= 1 and 0 <= v["t_c"] <= r.params.t_max + v["dt"]
    assert r.zone in (1, 2, 3) and (r.zone == 3) == (r.status == "ruptured")
    # at rupture M_max is set to M_Rupt; otherwise |M| < M_Rupt: rounding only
    assert v["M_max"] <= v["M_Rupt"] * (1 + 1e-12)


@property_settings(120)
@given(cases)
def test_invariants_over_the_input_range(case):
    check_invariants(simulate(case, PARAMS))


@property_settings(30)
@given(cases, st.sampled_from(["keep", "reset"]), st.sampled_from(["crook", "hertz"]))
# Hertz unloading leaves W_Cont = -3.7e-7 E_in here, a quadrature error that a tolerance
# of 1e-9 E_in would wrongly refuse
@example(Case(D_b=0.375, D_t=1.0, v_in=1.0), "keep", "hertz")
def test_invariants_with_other_contact_options(case, memory, unloading):
    p = PARAMS.replace(contact_memory=memory, contact_unloading=unloading)
    check_invariants(simulate(case, p))


@pytest.mark.parametrize("stepping, N", [("explicit", 81), ("implicit", 321)])
def test_contact_bound_is_not_vacuous(stepping, N):
    """The quadrature bound of W_Cont stays small against the contact work the Crook law
    dissipates (about 2/7 of E_in), so the check can still refuse a wrong contact term.
    The bound goes as dt^2: the implicit step at N = 81 is 5x the explicit one, and its
    bound (half the contact work there) only has that power from N = 321 on."""
    r = simulate(Case(D_b=0.375, D_t=1.0, v_in=1.0), PARAMS.replace(stepping=stepping, N=N))
    assert contact_quadrature_bound(r) < 0.1 * r.values["W_Cont"]


@pytest.mark.parametrize("case", [
    Case(0.3, 1.2, 60.0), Case(2.0, 0.1, 60.0), Case(2.0, 1.2, 0.5), Case(0.3, 0.1, 0.5),
    Case(2.0, 0.1, 0.5), Case(0.3, 1.2, 0.5), Case(2.0, 1.2, 60.0), Case(0.3, 0.1, 60.0),
])
def test_invariants_at_the_corners(case):
    check_invariants(simulate(case, PARAMS))
