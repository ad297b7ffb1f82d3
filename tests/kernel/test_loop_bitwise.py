"""The time loop gives exactly (bit for bit) the outputs it gave before it was split into
phase functions.

``data/loop_bitwise.npz`` was written by ``data/make_loop_bitwise.py`` with the loop as it
was (one function), for 26 cases that take every branch: ruptures in and between contacts,
multi-contact impacts, keep/reset memory, Hertz unloading, elastic bending, the full chain,
beta = 0 to t_max, early_stop off, lagged damping, moments at connections only, N = 161 and
321, a cut run, free_stem = escape, off-centre hits on and between nodes, spring and cable
supports, and time series.  A restructuring that keeps every floating-point operation in
the same order changes nothing; any reordering shows as a difference in the last bits of
the energies or the velocities, so the comparison is exact (nan where nan).  The set was
written with the explicit step (``stepping = explicit``), which must stay exactly that loop.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from kernel import Case, ModelParams
from kernel import layout as Y
from kernel.integrate import integrate
from kernel.scene import build_scene

DATA = Path(__file__).resolve().parent.parent / "data" / "loop_bitwise.npz"
_ref = np.load(DATA)
CASES = {row[0]: row[1:] for row in json.loads(str(_ref["cases"]))}
P = ModelParams(max_R_D=7.0, dp_tolerance=0.0, stepping="explicit")


def _loop(D_b, D_t, v_in, opts, series_dt, cut_at):
    p = P.replace(**opts)
    scene = build_scene(Case(D_b, D_t, v_in), p, series_dt, cut_at)
    rec_every = scene.inputs.rec_every
    n_rec_max = scene.n_steps // rec_every + 2 if rec_every else 0
    contacts = np.full((p.max_contacts, Y.N_CONTACT_FIELDS), np.nan)
    series = np.zeros((n_rec_max, Y.N_SERIES))
    out = np.zeros(Y.N_OUT)
    n_rec = integrate(scene.stem.conn, scene.stem.node, scene.inputs, contacts, series, out)
    return out, contacts, series[:n_rec]


@pytest.mark.parametrize("name", sorted(CASES))
def test_outputs_are_bit_for_bit_those_of_the_unsplit_loop(name):
    got = dict(zip(("out", "contacts", "series"), _loop(*CASES[name])))
    for what, new in got.items():
        old = _ref[f"{name}/{what}"]
        assert new.shape == old.shape, f"{name} {what}: shape {new.shape} != {old.shape}"
        same = (new == old) | (np.isnan(new) & np.isnan(old))
        assert same.all(), (f"{name} {what}: {int((~same).sum())} values differ, first at "
                            f"{np.argwhere(~same)[0]}")


def test_the_set_takes_every_branch():
    """What the docstring claims is in the set (else the test proves less)."""
    outs = {n: _ref[f"{n}/out"] for n in CASES}
    st = [int(o[Y.O_STATUS]) for o in outs.values()]
    assert st.count(Y.STATUS_RUPTURED) >= 5 and Y.STATUS_UNRESOLVED in st
    assert any(o[Y.O_RUPT_CONTACT] >= 2 for o in outs.values())
    assert any(o[Y.O_CUT] == 1 for o in outs.values())
    assert any(o[Y.O_W_SUPP] != 0 for o in outs.values())
    assert any(_ref[f"{n}/series"].shape[0] > 0 for n in CASES)
    opts = [row[3] for row in CASES.values()]
    for key in ("x_impact", "supports", "damping", "bending", "symmetry", "beta",
                "early_stop", "contact_memory", "contact_unloading", "moment_estimate"):
        assert any(key in o for o in opts), key
