"""The free stem on a coarser chain (kernel/free_stem.py, option free_stem_nodes).

A run cut at the escape hands its state on; handed on to the same chain, the two runs are
the uncut run bit for bit, so carrying the running state from one run to the next loses
nothing.  On a coarser chain,
what is final at the escape (dp_norm, the contacts, the energies) stays exactly the fine
run's, and what the free stem still changes (M_max, w_mid_max, the zone) stays within
a small fraction of the accuracy the reported runs have against the converged reference
(docs/accuracy.md: p99 0.4 % for M_max, 0.14 % for w_mid_max)."""
from __future__ import annotations

import numpy as np
import pytest

from kernel import Case, GroupRule, ModelParams, ParameterError, layout as Y
from kernel.free_stem import NotNested, coarse_state, go_on, node_map
from kernel.integrate import integrate, integrate_from, integrate_handing_on
from kernel.refine import controlled
from kernel.run import _buffers, simulate, simulate_once
from kernel.scene import build_scene

from test_cut_runs import FINAL_AT_ESCAPE, _ids

P = ModelParams(dp_tolerance=0.0, spacing="uniform")

CASES = [
    (Case(0.5759, 0.40, 5.0), {}),                                # one contact
    (Case(0.5759, 0.20, 5.0), {}),                                # three contacts, yielded
    (Case(0.9578, 0.55, 17.5), {}),                               # two contacts, yielded
    (Case(0.5759, 0.40, 12.5), {"symmetry": "full"}),             # the whole chain
    (Case(0.6, 0.5, 10.0), {"x_impact": 3.05}),                   # between two nodes
    (Case(0.6, 0.5, 10.0), {"supports": "spring", "k_support": 5e6, "c_support": 1e4}),
    (Case(0.5759, 0.40, 12.5), {"bending": "elastic"}),
    (Case(0.5759, 0.40, 12.5), {"spacing": "graded", "N": 161}),
    (Case(0.5759, 0.40, 12.5), {"damping": "explicit", "stepping": "explicit", "N": 161}),
]


@pytest.mark.parametrize("case, options", CASES, ids=_ids)
def test_handing_on_to_the_same_chain_gives_the_uncut_run_bit_for_bit(case, options):
    # with time series too: after the hand-over nothing but the series ties the state to
    # its instant (a run that went on one step off would end with the same outputs)
    p = P.replace(**options)
    whole = build_scene(case, p, 1e-3)
    c1, s1, o1 = _buffers(whole, p.max_contacts)
    n1 = integrate(whole.stem.conn, whole.stem.node, whole.inputs, c1, s1, o1)

    cut = build_scene(case, p, 1e-3, 1)
    c2, s2, o2 = _buffers(cut, p.max_contacts)
    n2, carry, links, nodes = integrate_handing_on(cut.stem.conn, cut.stem.node, cut.inputs,
                                                   c2, s2, o2)
    assert o2[Y.O_CUT] == 1.0 and o2[Y.O_STEPS] < o1[Y.O_STEPS]
    carry, links, nodes = coarse_state(cut.stem, cut.stem, carry, links, nodes, cut.dt,
                                       cut.dt, p.bending == "elastic")
    assert carry.E_shift == 0.0
    # on the same chain the clock goes on as it was (the carry's next n)
    n2 += integrate_from(cut.stem.conn, cut.stem.node, cut.inputs._replace(cut_at=0), carry,
                         links, nodes, c2, s2[n2:], o2)[0]
    np.testing.assert_array_equal(o2, o1)
    np.testing.assert_array_equal(c2, c1)
    assert n2 == n1
    np.testing.assert_array_equal(s2[:n2], s1[:n1])


@pytest.mark.parametrize("f", [2, 4])
@pytest.mark.parametrize("case, options", CASES, ids=_ids)
def test_a_coarser_free_stem_keeps_what_the_escape_decided(case, options, f):
    p = P.replace(**options)
    fine = simulate_once(case, p.replace(free_stem_nodes=0))
    coarse = simulate_once(case, p.replace(free_stem_nodes=(p.N - 1) // f + 1))
    assert (coarse.status, coarse.group, coarse.zone, coarse.n_contacts,
            coarse.rupture_contact, coarse.cut) == (fine.status, fine.group, fine.zone,
                                                    fine.n_contacts, fine.rupture_contact, 0)
    for name in FINAL_AT_ESCAPE:
        if name != "dt":
            assert coarse.values[name] == fine.values[name], name
    np.testing.assert_array_equal(coarse.contacts, fine.contacts)
    # what the free stem still does, on a chain f times coarser: measured within 2.4e-4
    for name in ("M_max", "w_mid_max"):
        assert coarse.values[name] == pytest.approx(fine.values[name], rel=1e-3), name
    if fine.status == "ok":
        assert coarse.steps < fine.steps
    # the coarse chain starts from a state not quite its own (free_stem.py): measured at
    # most 9.6e-4 of E_in here, against the 1e-2 that declares a run unstable
    assert coarse.values["energy_residual"] < 1.5e-3


def test_the_free_stem_that_deflects_most_after_the_escape_is_followed():
    """On soft springs the largest deflection comes after the block has left (up to 1.4x
    what the impact did); the coarse chain follows it to within 1e-3 of the fine one."""
    case = Case(0.5758823822969722, 0.65, 5.0)
    p = P.replace(supports="spring", k_support=1e6, c_support=6900.0)
    fine = simulate_once(case, p.replace(free_stem_nodes=0))
    escape = simulate_once(case, p.replace(free_stem="escape"))
    for f in (2, 4):
        coarse = simulate_once(case, p.replace(free_stem_nodes=(p.N - 1) // f + 1))
        assert coarse.w_mid_max == pytest.approx(fine.w_mid_max, rel=1e-3)
        assert coarse.w_mid_max > 1.4 * escape.w_mid_max
        assert coarse.steps < 0.6 * fine.steps


@pytest.mark.parametrize("N", [161, 321])
def test_the_default_free_chain_follows_the_later_deflection(N):
    """The defaults (graded chain, free stem on 41 nodes) against the run's own chain to
    the end, where the free stem deflects most after the escape (soft springs) and on a
    yielded multi-contact impact: within 1e-3."""
    p = ModelParams(dp_tolerance=0.0, N=N)
    for case, options in [(Case(0.5758823822969722, 0.65, 5.0),
                           {"supports": "spring", "k_support": 1e6, "c_support": 6900.0}),
                          (Case(0.5759, 0.20, 5.0), {})]:
        q = p.replace(**options)
        fine, coarse = simulate_once(case, q.replace(free_stem_nodes=0)), simulate_once(case, q)
        assert coarse.zone == fine.zone and coarse.dp_norm == fine.dp_norm
        for name in ("M_max", "w_mid_max"):
            assert coarse.values[name] == pytest.approx(fine.values[name], rel=1e-3), name
        assert coarse.steps < 0.7 * fine.steps


def test_error_control_decides_as_on_the_fine_chain():
    """Its estimate uses only what the escape decided, so every level, the estimate and the
    reported dp_norm are the fine chain's."""
    case = Case(0.5759, 0.20, 5.0)
    a = controlled(case, ModelParams(free_stem_nodes=0), GroupRule(), 0.0, simulate_once)
    b = controlled(case, ModelParams(free_stem_nodes=41), GroupRule(), 0.0, simulate_once)
    assert (b.N, b.dp_norm, b.dp_norm_error, b.dp_converged, b.zone, b.group) == \
        (a.N, a.dp_norm, a.dp_norm_error, a.dp_converged, a.zone, a.group)
    assert b.steps < a.steps


def test_the_coarse_clock_starts_at_the_fine_run_next_step():
    from kernel.layout import Carry
    carry = Carry(*([0.0] * len(Carry._fields)))
    c, n_steps = go_on(carry, 0.4, 1e-4, 2.0)
    assert c.n_first == 1 and c.t_origin + 1 * 1e-4 == pytest.approx(0.4, abs=1e-15)
    assert c.t_origin + n_steps * 1e-4 >= 2.0 > c.t_origin + (n_steps - 1) * 1e-4


def test_the_series_go_on_at_the_coarse_step():
    case = Case(0.5759, 0.20, 5.0)
    p = P.replace(free_stem_nodes=41, N=161)
    r = simulate_once(case, p, series_dt=1e-3)
    t = r.series["t"]
    assert np.all(np.diff(t) > 0) and t[-1] == pytest.approx(r.values["t_end"], abs=2e-3)
    assert r.series["F"][t > r.values["t_c"] + 1e-3].max() == 0.0


def test_the_free_chain_is_the_coarsest_nested_one_keeping_the_nodes_asked_for():
    p = ModelParams(free_stem_nodes=41)
    assert [p.free_chain_N(N) for N in (21, 41, 81, 161, 321, 641, 101, 75)] == \
        [21, 41, 41, 41, 41, 41, 51, 75]
    assert ModelParams(free_stem_nodes=0).free_chain_N(321) == 321
    assert ModelParams(free_stem_nodes=100).free_chain_N(641) == 161


@pytest.mark.parametrize("value", [3, -1])
def test_a_free_chain_of_fewer_than_four_segments_is_refused(value):
    with pytest.raises(ParameterError, match="free_stem_nodes"):
        ModelParams(free_stem_nodes=value)


def test_a_chain_that_does_not_nest_is_refused():
    with pytest.raises(NotNested):
        node_map(np.linspace(0.0, 5.0, 11), np.array([0.0, 1.25, 5.0]))
    np.testing.assert_array_equal(node_map(np.linspace(0.0, 5.0, 11),
                                           np.linspace(0.0, 5.0, 6)), [0, 2, 4, 6, 8, 10])


def test_simulate_records_the_option():
    r = simulate(Case(0.5759, 0.40, 5.0), ModelParams(free_stem_nodes=41))
    assert r.params.free_stem_nodes == 41


def test_a_run_no_larger_than_the_free_chain_keeps_its_own():
    case = Case(0.5759, 0.20, 5.0)
    a = simulate_once(case, P.replace(N=41, free_stem_nodes=0))
    b = simulate_once(case, P.replace(N=41, free_stem_nodes=41))
    da, db = a.to_dict(), b.to_dict()
    for d in (da, db):
        d.pop("wall_time"), d.pop("options")
    assert da == db
