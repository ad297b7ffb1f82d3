"""Off-centre hits (x_impact, docs/model.md section 10 (scenes beyond the study)): the default scene is unchanged, the
static closed form under an off-centre load with shear, energy, continuity across a node,
convergence, the chain chosen, and the stop rule."""
from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from kernel import Case, ModelParams
from kernel import layout as Y
from kernel.params import ParameterError
from beam_measures import contact_slope
from legacy_inputs import from_legacy, to_legacy
from kernel.run import simulate_once as simulate
from kernel.scene import build_scene

from test_closed_forms import E, L, NU, section, timoshenko_omega
from test_supports import changed_outputs

DATA = Path(__file__).resolve().parents[1] / "data"


def _reference_cases():
    spec = importlib.util.spec_from_file_location("make_ref", DATA / "make_kernel_reference.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.P, mod.CASES


def test_default_scenes_are_the_reference_inputs():
    """build_scene gives, for the 26 reference cases (tests/data/make_kernel_reference.py,
    all with the default scene), bitwise the loop inputs stored there; the slots added since hold the
    defaults (pinned, a hit on the contact node).  With test_kernel_equivalence (same
    inputs -> same outputs) the default results are unchanged."""
    ref = np.load(DATA / "kernel_reference.npz")
    P, cases = _reference_cases()
    for name, D_b, D_t, v_in, opts, series_dt in cases:
        # the stored inputs are the explicit step's (stepping = explicit)
        scene = build_scene(Case(D_b, D_t, v_in), P.replace(stepping="explicit", **opts),
                            series_dt)
        np.testing.assert_array_equal(scene.stem.conn, ref[f"{name}/conn"], err_msg=name)
        np.testing.assert_array_equal(scene.stem.node, ref[f"{name}/node"], err_msg=name)
        inp = scene.inputs
        np.testing.assert_array_equal(to_legacy(inp), ref[f"{name}/sc"], err_msg=name)
        assert inp == from_legacy(ref[f"{name}/sc"]), name


@pytest.mark.parametrize("kw, fragment", [
    (dict(x_impact=0.1), "at least one segment"),
    (dict(x_impact=9.95), "at least one segment"),
    (dict(x_impact=-1.0), "x_impact=-1.0"),
    (dict(x_impact=0.3), "at least one segment (0.5 m)"),   # error control's quarter run
    (dict(x_impact=3.0, symmetry="half"), "needs a centred hit"),
])
def test_bad_load_point_refused(kw, fragment):
    with pytest.raises(ParameterError, match=fragment.replace("(", r"\(").replace(")", r"\)")):
        ModelParams(**kw)


def test_chain_chosen_and_recorded():
    assert ModelParams().chain == "half"
    assert ModelParams(x_impact=5.0).chain == "half"
    assert ModelParams(x_impact=3.0).chain == "full"
    assert ModelParams(symmetry="full").chain == "full"
    assert ModelParams(symmetry="half", x_impact=5.0).chain == "half"
    assert ModelParams(L=8.0, x_impact=4.0).chain == "half"
    assert ModelParams(L=8.0, x_impact=5.0).chain == "full"
    # the option is recorded as given, the chain beside it
    assert ModelParams(x_impact=3.0).as_dict()["symmetry"] == "auto"
    assert ModelParams(symmetry="full").as_dict()["symmetry"] == "full"
    r = simulate(Case(0.6, 0.6, 10.0), ModelParams(dp_tolerance=0.0, x_impact=3.0, t_max=0.05))
    assert r.to_dict()["options"]["symmetry"] == "auto"
    assert r.params.chain == "full" and not r.params.half_chain
    # a recorded option set builds again
    ModelParams(**{k: v for k, v in r.to_dict()["options"].items()
                   if k in ModelParams.__dataclass_fields__})


def offcentre_flexibility(a, D_t, kappa=0.9):
    """Deflection under a point load at a, per unit load [m/N] (simply supported,
    Timoshenko): a^2 b^2 / (3 E I L) + a b / (L kappa G A), b = L - a."""
    A, I = section(D_t)
    G = E / (2.0 * (1.0 + NU))
    b = L - a
    return a * a * b * b / (3.0 * E * I * L) + a * b / (L * kappa * G * A)


def quasi_static_slope(x_impact, kappa=0.9, N=41):
    """w/F under the block for a heavy slow block (as test_closed_forms' pinned test)."""
    D_t, D_b = 0.8, 1.0
    flex = offcentre_flexibility(x_impact, D_t, kappa)
    ratio = 30.0
    omega_1 = timoshenko_omega(1, D_t, kappa)
    m_b = ratio ** 2 / (flex * omega_1 ** 2)
    t_half = math.pi * math.sqrt(flex * m_b)
    p = ModelParams(N=N, bending="elastic", contact_unloading="hertz", beta=0.0, kappa=kappa,
                    dp_tolerance=0.0, x_impact=x_impact,
                    rho_b=m_b / (math.pi * D_b ** 3 / 6.0), t_max=3.0 * t_half + 0.5)
    r = simulate(Case(D_b=D_b, D_t=D_t, v_in=0.1), p, series_dt=1e-4)
    assert r.status == "ok" and r.n_contacts == 1
    return contact_slope(r.series) / flex


@pytest.mark.parametrize("x_impact", [3.75, 3.8])
@pytest.mark.parametrize("kappa", [0.9, 0.05])
def test_quasi_static_offcentre_deflection(x_impact, kappa):
    """On a node (3.75 m = node 15 of N = 41) and between nodes (3.8 m, xi = 0.2).
    Tolerance: 2e-3 as the centred test (midpoint-rule bending flexibility O(l^2), the
    stem's inertia (1/30)^2), plus, between nodes, the hat functions' shear error: in the
    loaded segment the chain carries the mean shear instead of the jump, which lowers the
    shear flexibility by xi (1 - xi) l L / (a b) of itself (first order in l): 1.7 % of the
    shear share (1.4 % of the flexibility at kappa = 0.9, 21 % at 0.05); and the straight
    line between the nodes under the curved bending deflection, short by about
    w'' l^2 xi (1 - xi) / 2, i.e. 1.5 xi (1 - xi) l^2 / (a b) of w (6.4e-4 here)."""
    D_t, l = 0.8, L / 40
    ratio = quasi_static_slope(x_impact, kappa)
    A, I = section(D_t)
    a, b = x_impact, L - x_impact
    shear_share = 1.0 - (a * a * b * b / (3.0 * E * I * L)) / offcentre_flexibility(a, D_t, kappa)
    xi = (x_impact / l) % 1.0
    shear_err = shear_share * xi * (1.0 - xi) * l * L / (a * b)
    interp_err = 1.5 * xi * (1.0 - xi) * l * l / (a * b)
    print(f"x = {x_impact} m, kappa = {kappa}: (w/F) / Timoshenko = {ratio:.6f} "
          f"(shear share {shear_share:.4f}, predicted shear deficit {shear_err:.2e})")
    assert abs(ratio - 1.0) < 2e-3 + shear_err + interp_err
    assert abs(ratio - 1.0) < shear_share      # the shear term is resolved


@pytest.mark.parametrize("kw", [dict(), dict(supports="spring", k_support=2e6),
                                dict(supports="cable", k_support=2e6)])
def test_offcentre_energy_balance(kw):
    """Elastic bending, Hertz contact, beta = 0, off-centre between nodes: the contact's
    work on the interpolated w balances (hat functions both ways); the residual stays the
    scheme's O(dt^2) (below 1e-3, as the centred runs)."""
    p = ModelParams(N=41, t_max=0.3, early_stop=False, bending="elastic",
                    contact_unloading="hertz", beta=0.0, dp_tolerance=0.0, x_impact=3.1, **kw)
    r = simulate(Case(0.6, 0.3, 10.0), p)
    print(kw, f"residual {r.energy_residual:.2e}")
    assert r.energy_residual < 1e-3


def _outputs(x):
    r = simulate(Case(0.6, 0.6, 10.0), ModelParams(dp_tolerance=0.0, x_impact=x, t_max=0.1,
                                                   early_stop=False))
    return np.array([r.dp_norm, r.F_max, r.M_max, r.w_mid_max, r.t_c])


def test_hit_moving_across_a_node_is_continuous():
    """3.75 m is node 30 of N = 81 (l = 0.125 m).  Moving the hit by 1e-4 l either side
    changes the outputs by far less than moving it by half a segment does (the hat
    functions are continuous in x; the moment extrapolation switches its connections at
    the node, an O(l^3) step)."""
    l = L / 80
    at = _outputs(3.75)
    near = [_outputs(3.75 + s * 1e-4 * l) for s in (-1, 1)]
    far = _outputs(3.75 + 0.5 * l)
    for n in near:
        jump = np.abs(n - at) / np.abs(at)
        step = np.abs(far - at) / np.abs(at)
        print("relative change at 1e-4 l:", jump, " at l/2:", step)
        assert np.all(jump < 1e-3)
        assert np.all(jump[:2] < 0.05 * step[:2] + 1e-9)


@pytest.mark.slow
def test_convergence_order_offcentre_between_nodes():
    """dp_norm and F_max of an elastic single-contact hit at 3.8 m (between nodes at every
    N below) at N = 41, 81, 161, 321: the observed order from successive differences."""
    x = 3.8
    vals = []
    for N in (41, 81, 161, 321):
        r = simulate(Case(0.6, 0.6, 5.0), ModelParams(N=N, dp_tolerance=0.0, x_impact=x,
                                                      bending="elastic", t_max=0.1,
                                                      early_stop=False))
        vals.append((r.dp_norm, r.F_max, r.M_max))
    v = np.array(vals)
    d = np.abs(np.diff(v, axis=0))
    orders = np.log2(d[:-1] / d[1:])
    print("values", v, "\norders (dp_norm, F_max, M_max):", orders)
    # at least first order (the hat functions' shear error is O(l)); the finest pair
    assert np.all(orders[-1] > 0.8)


def test_early_stop_changes_no_output_offcentre():
    """Off-centre the second mode is excited: the settle time waits for it (scene.py).
    Rerun to twice t_max with the stop off: no output changes."""
    case = Case(0.6, 0.6, 10.0)
    a = simulate(case, ModelParams(dp_tolerance=0.0, x_impact=3.1))
    b = simulate(case, ModelParams(dp_tolerance=0.0, x_impact=3.1, early_stop=False,
                                   t_max=4.0))
    assert a.status == b.status == "ok" and a.t_end < 0.6 * b.t_end
    np.testing.assert_array_equal(a.contacts, b.contacts)
    changed = changed_outputs(a, b)
    assert not changed, changed
