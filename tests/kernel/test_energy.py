"""Energy balance of docs/model.md section 7 (what each case reports): W_Ext = W_Int + W_Cont + dE_k(stem) + W_Damp.

* with damping off and elastic bending the residual is the integration error only: it falls
  as dt^2 (docs/model.md section 9 (closed-form checks));
* with the defaults it stays below 1e-4 of the impact energy on the reference cases;
* every term has the sign the physics gives it, and the reported terms close the balance.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from kernel import Case, ModelParams
# single runs at the N asked: these tests are of the numerics, not of the error control
from kernel.run import simulate_once as simulate

REFERENCE = [Case(0.575, 0.75, 5.0), Case(0.915, 0.575, 5.0), Case(1.175, 0.60, 5.0)]


# (stepping, the option that halves the step, its values, the residual bound at the
# smallest step): the implicit step is about 5x the explicit one at N = 41 (25x the
# residual: measured 2.2e-5 .. 3.5e-5 there)
STEP_HALVING = [("explicit", "dt_safety", (0.8, 0.4, 0.2), 2e-6),
                ("implicit", "step_factor", (3.0, 1.5, 0.75), 5e-5)]


@pytest.mark.parametrize("stepping, knob, values, bound", STEP_HALVING,
                         ids=[s[0] for s in STEP_HALVING])
@pytest.mark.parametrize("unloading", ["hertz", "crook"])
def test_residual_second_order_in_dt(unloading, stepping, knob, values, bound):
    """beta = 0, elastic bending: residual(dt) ~ dt^2 (two contacts, case 0.915/0.575)."""
    case = Case(0.915, 0.575, 5.0)
    res, dts = [], []
    for s in values:
        r = simulate(case, ModelParams(N=41, bending="elastic", beta=0.0, stepping=stepping,
                                       contact_unloading=unloading, **{knob: s}))
        assert r.status == "ok" and r.n_contacts == 2
        res.append(r.energy_residual)
        dts.append(r.dt)
    res = np.array(res)
    order = np.log(res[:-1] / res[1:]) / np.log(np.array(dts[:-1]) / np.array(dts[1:]))
    print(f"{unloading}: residuals {res}, observed orders {order}")
    assert np.all(np.diff(res) < 0)
    # leapfrog + trapezoidal works are second order; the residual is their O(dt^2) error
    # (already in the asymptotic range at these steps: the measured orders are 2.000)
    assert np.all((order > 1.8) & (order < 2.2))
    assert res[-1] < bound


@pytest.mark.parametrize("stepping, bound", [("explicit", 1e-4), ("implicit", 1e-3)])
@pytest.mark.parametrize("case", REFERENCE, ids=lambda c: f"{c.D_b}-{c.D_t}")
def test_default_residual_small(case, stepping, bound):
    # the integration's residual, on one chain (the free stem on a coarser one adds the
    # hand-over's start: tests/kernel/test_free_stem.py)
    r = simulate(case, ModelParams(free_stem_nodes=0, stepping=stepping))
    print(f"{case}: residual {r.energy_residual:.2e}, status {r.status}, "
          f"{r.n_contacts} contact(s)")
    assert r.status == "ok"
    # the derived step gives an O((omega dt)^2) residual, measured 3e-6..2.2e-5 here with
    # the explicit step, 7.5e-5..5.4e-4 with the implicit one (5x longer at N = 81)
    assert 0.0 < r.energy_residual < bound


SIGN_CASES = REFERENCE + [
    Case(0.8116830365159924, 0.25, 12.5),     # ruptured between contacts
    Case(1.24, 0.35, 30.0),                   # ruptured during the first contact
    Case(0.5758823822969722, 0.35, 10.0),     # group C
    Case(0.7132662250107106, 0.2, 5.0),       # six contacts, yielded (zone 2)
    Case(1.1171412268726133, 0.65, 7.5),      # barely yielded: W_plastic < 0 by default
]


@pytest.mark.parametrize("case", SIGN_CASES, ids=lambda c: f"{c.D_b:.3f}-{c.D_t}-{c.v_in}")
def test_energy_terms_signs_and_closure(case):
    # on one chain: the hand-over to a coarser free stem books an E_shift that the series'
    # terms do not show (tests/kernel/test_free_stem.py)
    r = simulate(case, ModelParams(free_stem_nodes=0), series_dt=1e-4)
    v = r.values
    m_b = 2800.0 * case.V_b
    E_in = 0.5 * m_b * case.v_in ** 2
    assert v["E_in"] > 0 and v["E_in"] == pytest.approx(E_in, rel=1e-12)
    # the block can only lose energy to the stem: the contact never pulls
    assert v["W_Ext"] > 0
    assert v["W_Ext"] <= E_in * (1 + 1e-12)
    if r.status == "ok":
        # after the last contact the block flies freely: W_Ext is exactly -Delta E_k(block)
        assert v["W_Ext"] == pytest.approx(E_in - 0.5 * m_b * v["v_out"] ** 2, rel=1e-12)
    assert v["dE_k_stem"] >= 0
    assert v["W_Damp"] >= 0                   # viscous damping only dissipates
    assert v["E_strain_rec"] >= 0
    # Crook unloading dissipates in the contact; at rupture the contact may still be
    # loaded, and its work is then stored energy, also >= 0 (F >= 0 while alpha > 0)
    assert v["W_Cont"] >= 0
    # the reported terms close the balance to within the reported residual (the final
    # snapshot is one of the steps whose residual enters the maximum; 1e-12: rounding)
    total = v["W_Int"] + v["W_Cont"] + v["dE_k_stem"] + v["W_Damp"]
    assert abs(v["W_Ext"] - total) <= v["energy_residual"] * E_in * (1 + 1e-9) + 1e-12 * E_in
    # ... and so do the recorded series, at every output time
    s = r.series
    sums = s["W_bend"] + s["W_shear"] + s["W_Cont"] + s["dE_k_stem"] + s["W_Damp"]
    assert np.all(np.abs(s["W_Ext"] - sums) <= (s["residual"] + 1e-12) * E_in * (1 + 1e-9))
    assert np.all(s["residual"] <= v["energy_residual"])
    assert np.all(s["dE_k_stem"] >= 0)
    assert np.all(s["W_Damp"] >= -1e-12 * E_in)
    assert np.all(np.diff(s["W_Damp"]) >= -1e-9 * E_in)
    # W_Ext(t) rises while the block is pushed, and never exceeds what it brought
    assert np.all(s["W_Ext"] <= E_in * (1 + 1e-12))


@pytest.mark.parametrize("case", SIGN_CASES[:3] + SIGN_CASES[5:],  # not the ruptured
                         ids=lambda c: f"{c.D_b:.3f}-{c.D_t}-{c.v_in}")
def test_plastic_work_nonnegative_with_dissipative_law(case):
    """W_plastic = W_Int - E_strain_rec >= 0 when unloading is at least as stiff as the
    elastic loading (E_Unld >= MOE).  With the study's E_Unld = 6984 MPa < MOE it is not:
    see test_bending_law.test_first_yield_cycle_work."""
    r = simulate(case, ModelParams(E_Unld=9.2e9))
    assert r.W_plastic >= -1e-12 * r.E_in
    # elastic bending stores everything: the trapezoidal strain work telescopes exactly to
    # 1/2 k phi^2 + 1/2 k_s s^2 (rounding only)
    e = simulate(case, ModelParams(bending="elastic"))
    assert abs(e.W_plastic) <= 1e-9 * e.E_in
