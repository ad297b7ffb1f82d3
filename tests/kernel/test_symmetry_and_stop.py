"""Two shortcuts the kernel takes must change no result:

* the symmetric half model (docs/model.md section 1 (the scene)) against the whole chain;
* the early stop (section 6) against running every case to t_max.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from kernel import Case, ModelParams
# single runs at the N asked: these tests are of the numerics, not of the error control
from kernel.run import simulate_once as simulate
from kernel.result import SCALARS

L = 10.0


def grid_D_b(k):
    """Block diameter of volume index k of the default grid (docs/model.md section 8 (the grid))."""
    V = np.linspace(0.1, 1.0, 11)[k]
    return float((6.0 * V / math.pi) ** (1.0 / 3.0))


ENERGIES = {name for name, unit, _ in SCALARS if unit == "J"}
VELOCITIES = {name for name, unit, _ in SCALARS if unit == "m s-1"}
POSITIONS = {"x_M_max", "x_rupture"}

# ------------------------------------------------------------------ half vs full model

SYMMETRY_CASES = [
    (Case(grid_D_b(0), 0.40, 5.0), {}),      # one contact, elastic (zone 1)
    (Case(grid_D_b(0), 0.20, 5.0), {}),      # three contacts, yielded (group B, zone 2)
    (Case(grid_D_b(1), 0.20, 5.0), {}),      # six contacts
    (Case(grid_D_b(1), 0.20, 7.5), {}),      # ruptured during the second contact
    (Case(grid_D_b(2), 0.25, 12.5), {}),     # ruptured between contacts
    (Case(1.24, 0.35, 30.0), {}),            # ruptured during the first contact
    # the rupture test at the connections only: the break is at a mirror pair
    (Case(1.24, 0.35, 30.0), {"moment_estimate": "connections"}),
]


@pytest.mark.parametrize("case, options", SYMMETRY_CASES,
                         ids=lambda x: f"{x.D_b:.3f}-{x.D_t}-{x.v_in}" if isinstance(x, Case)
                         else "-".join(x.values()))
def test_half_model_equals_full_model(case, options):
    h = simulate(case, ModelParams(symmetry="half", **options))
    f = simulate(case, ModelParams(symmetry="full", **options))
    assert (h.status, h.group, h.zone, h.n_contacts, h.rupture_contact, h.steps) == \
        (f.status, f.group, f.zone, f.n_contacts, f.rupture_contact, f.steps)
    # rtol 1e-8: both models do the same operations on mirror-equal numbers except for the
    # summation order of the two mirror shear forces at the mid-span node (the half model
    # doubles one of them), so they differ by rounding (1e-16 per step) accumulated over
    # <= 3e4 steps, observed <= 2e-12.  Any modelling difference between the two (mass or
    # held rotation at the mirror, force or energy scale) is >= 1e-3.  Quantities that are
    # a near-cancelling difference (W_plastic of an elastic stem ~1e-12 E_in) get an
    # absolute floor of 1e-9 E_in (1e-9 v_in for velocities).
    E_in = h.E_in
    worst = 0.0
    for name, hv in h.values.items():
        fv = f.values[name]
        if name == "wall_time":
            continue
        if name in POSITIONS:
            # a symmetric pair of connections is one answer: the half model can only name
            # the left one, the full model may name the right one (it does, at a rupture
            # with moment_estimate = connections); compare the distance from mid-span
            hv, fv = abs(hv - L / 2), abs(fv - L / 2)
        if math.isnan(hv) or math.isnan(fv):
            assert math.isnan(hv) and math.isnan(fv), name
            continue
        atol = 1e-9 * E_in if name in ENERGIES else 1e-9 * case.v_in if name in VELOCITIES \
            else 0.0
        if name == "energy_residual":
            # in units of E_in, a near-cancelling difference too (and the free stem's
            # hand-over books its kinetic-energy jump summed over each model's own nodes)
            atol = 1e-9
        assert fv == pytest.approx(hv, rel=1e-8, abs=atol), name
        if name not in ("W_plastic", "energy_residual") and hv != 0.0:
            worst = max(worst, abs(fv / hv - 1.0))
    assert h.contacts.shape == f.contacts.shape
    # contacts: start, end, impulse, F_peak, alpha_peak, then the two velocities
    floor = np.array([0, 0, 0, 0, 0, 1e-9 * case.v_in, 1e-9 * case.v_in])
    for row_h, row_f in zip(h.contacts, f.contacts):
        for a, b, atol in zip(row_h, row_f, floor):
            if math.isnan(a):
                assert math.isnan(b)
            else:
                assert b == pytest.approx(a, rel=1e-8, abs=atol)
    print(f"{case}: {h.status}, {h.n_contacts} contact(s), worst relative difference "
          f"{worst:.1e}")


# --------------------------------------------------------------------------- early stop

STOP_CASES = [
    Case(grid_D_b(0), 0.40, 5.0),     # A, zone 1
    Case(grid_D_b(0), 0.20, 5.0),     # B, three contacts, zone 2
    Case(grid_D_b(0), 0.35, 10.0),    # C (the grid's only one)
    Case(grid_D_b(1), 0.20, 5.0),     # six contacts: no group
    Case(grid_D_b(10), 0.80, 5.0),    # largest block on the thickest stem
    Case(grid_D_b(0), 0.80, 30.0),    # stiffest contact
    Case(grid_D_b(7), 0.65, 7.5),     # barely yielded
    Case(grid_D_b(2), 0.45, 15.0),    # B, zone 2
    Case(grid_D_b(3), 0.65, 25.0),    # B, zone 2, fast
    Case(grid_D_b(2), 0.80, 30.0),    # A, zone 2, fastest
]
NOT_PHYSICS = {"t_end", "steps", "wall_time", "energy_residual"}


@pytest.mark.parametrize("case", STOP_CASES, ids=lambda c: f"{c.D_b:.3f}-{c.D_t}-{c.v_in}")
def test_early_stop_changes_no_output(case):
    # the rule on one chain to the end (the free stem on a coarser chain follows it the same
    # way, tests/kernel/test_free_stem.py; without the early stop it stays on the run's own)
    p = ModelParams(free_stem_nodes=0)
    a = simulate(case, p)                                 # early stop (default t_max 2 s)
    # no early stop, over twice the default cap: on thin stems the settle time (the third
    # mode's decay) brings the early stop close to 2 s, so the longer run also checks that
    # nothing happens after the default cap
    b = simulate(case, p.replace(early_stop=False, t_max=4.0))
    assert a.status == "ok" and a.t_end < 0.6 * b.t_end
    assert b.t_end == pytest.approx(4.0, abs=2 * b.dt)
    # Exact equality: both runs take the same floating-point operations up to the early
    # stop, so every output recorded until then is bitwise equal; whatever differs comes
    # from after the stop, which is what the stop rule claims cannot happen.
    assert (a.status, a.group, a.zone, a.n_contacts, a.rupture_contact) == \
        (b.status, b.group, b.zone, b.n_contacts, b.rupture_contact)
    np.testing.assert_array_equal(a.contacts, b.contacts)
    changed = {k: (a.values[k], b.values[k]) for k in a.values if k not in NOT_PHYSICS
               and not (a.values[k] == b.values[k]
                        or (math.isnan(a.values[k]) and math.isnan(b.values[k])))}
    assert not changed, changed
    # the residual can only grow over the longer run
    assert b.energy_residual >= a.energy_residual


def test_early_stop_changes_no_output_without_damping():
    """Damping off is an allowed option (beta = 0): the stop may not change outputs then
    either.  The stop rule's part (2) argues from the damping of the higher modes; without
    it the free stem's modes beat and |M| reaches new maxima after the stop."""
    case = Case(grid_D_b(0), 0.50, 5.0)
    a = simulate(case, ModelParams(beta=0.0, free_stem_nodes=0))
    b = simulate(case, ModelParams(beta=0.0, free_stem_nodes=0, early_stop=False))
    assert a.status == b.status == "ok" and a.n_contacts == b.n_contacts
    np.testing.assert_array_equal(a.contacts, b.contacts)
    assert (a.M_max, a.w_mid_max) == (b.M_max, b.w_mid_max)
