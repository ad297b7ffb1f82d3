"""Per-case error control (kernel/refine.py): the estimate is honest, the refinement stops at
the cheapest level that meets the tolerance, N_max sets the flag, 'off' is the single run of
before, and the sweep's cube carries the new outputs."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from kernel import Case, ModelParams, simulate
from kernel import refine
from kernel import run as run_mod
from kernel.params import ParameterError, parse_value
from kernel.run import simulate_once

ROOT = Path(__file__).resolve().parents[2]
INTACT = Case(0.6, 0.5, 5.0)           # group A, zone 1
BROKEN = Case(1.2, 0.3, 20.0)          # breaks in the first contact

# the reference kernel (tests/data/make_kernel_reference.py), ModelParams() (N = 81, no
# error control): status, steps, dp_norm, M_max
BEFORE = {INTACT: ("ok", 9664, 1.3368905850954962, 187564.01494488466),
          BROKEN: ("ruptured", 118, 0.05259637035851892, 192707.2568666064)}


def _count_runs(monkeypatch) -> list[int]:
    """Count kernel runs (the N of each) made by simulate()."""
    calls: list[int] = []

    def counting(case, params, rule, series_dt=0.0, cut_at=0):
        calls.append(params.N)
        return simulate_once(case, params, rule, series_dt, cut_at)
    monkeypatch.setattr(run_mod, "simulate_once", counting)
    return calls


@pytest.mark.parametrize("case", [INTACT, BROKEN])
def test_tolerance_off_is_the_single_run_of_before(case, monkeypatch):
    # the code before error control followed the free stem on the run's own chain, with
    # the explicit step
    p = ModelParams(N=81, dp_tolerance=parse_value(ModelParams, "dp_tolerance", "off"),
                    free_stem_nodes=0, stepping="explicit")
    assert p.dp_tolerance == 0.0
    calls = _count_runs(monkeypatch)
    r = simulate(case, p)
    assert calls == [81]
    once = simulate_once(case, p)
    a, b = r.to_dict(), once.to_dict()
    a.pop("wall_time"), b.pop("wall_time")
    assert a == b                                   # bit for bit, every output
    assert r.N == 81 and r.dp_converged == -1 and math.isnan(r.dp_norm_error)
    status, steps, dp, m_max = BEFORE[case]
    # against the code before error control; 1e-12: work on the kernel's speed may change
    # the rounding, nothing more
    assert (r.status, r.steps) == (status, steps)
    assert r.dp_norm == pytest.approx(dp, rel=1e-12)
    assert r.M_max == pytest.approx(m_max, rel=1e-12)


def test_options_are_validated():
    with pytest.raises(ParameterError, match="dp_tolerance"):
        ModelParams(dp_tolerance=-1e-3)
    with pytest.raises(ParameterError, match="multiple of 4"):
        ModelParams(N=81 + 2)                        # the companion has no mid-span node
    with pytest.raises(ParameterError, match="N_max"):
        ModelParams(N=161, N_max=81)
    ModelParams(N=83, dp_tolerance=0.0)              # any odd N without error control
    r = simulate(INTACT, ModelParams(N=85, N_max=85, dp_tolerance=1.0))  # no quarter: a pair
    assert r.N == 85 and r.dp_converged == 1


def _levels_estimates(case, p):
    """(N, estimate) of every level error control may visit, from separate single runs."""
    runs = {N: simulate_once(case, p.replace(N=N, dp_tolerance=0.0))
            for N in [refine.coarser(refine.coarser(p.N)), refine.coarser(p.N)]
            + refine.levels(p)}
    out = []
    Ns = sorted(runs)
    for q, h, f in zip(Ns, Ns[1:], Ns[2:]):
        out.append((f, refine.estimate(runs[f], runs[h], runs[q]), runs[f]))
    return out


def test_refinement_stops_at_the_cheapest_level_that_meets_the_tolerance(monkeypatch):
    case = Case(0.8116830365159924, 0.25, 12.5)      # first-contact rupture: refines
    p = ModelParams(N=41, N_max=321)
    levels = _levels_estimates(case, p)
    ests = [e for _, e, _ in levels]
    # a tolerance between the estimates of two levels
    k = next(i for i in range(1, len(ests)) if ests[i] < min(ests[:i]))
    tol = 0.5 * (ests[k] + min(ests[:k]))
    calls = _count_runs(monkeypatch)
    pt = p.replace(dp_tolerance=tol)
    r = simulate(case, pt)
    expect_N, expect_est, expect_run = next((N, e, x) for N, e, x in levels
                                            if refine.accepted(x, e, pt))
    assert expect_N > levels[0][0]                   # the case did refine
    assert r.N == expect_N
    assert r.dp_converged == 1
    assert r.dp_norm == expect_run.dp_norm and r.dp_norm_error == expect_est
    assert calls == sorted(calls) and calls[-1] == expect_N   # coarse to fine, no run twice
    assert len(set(calls)) == len(calls)
    assert r.params.N == 41                          # the options as given, not the level


def test_n_max_reached_sets_the_flag():
    r = simulate(INTACT, ModelParams(N=41, N_max=81, dp_tolerance=1e-12))
    assert r.N == 81 and r.dp_converged == 0
    assert "not met" in r.message
    assert r.dp_norm_error > 1e-12
    assert r.dp_norm == simulate_once(INTACT, ModelParams(N=81, dp_tolerance=0.0)).dp_norm
    ok = simulate(INTACT, ModelParams(N=41, dp_tolerance=1.0))
    assert ok.N == 41 and ok.dp_converged == 1


def test_an_outcome_change_between_levels_counts_the_full_difference():
    half = simulate_once(BROKEN, ModelParams(N=41, dp_tolerance=0.0))
    fine = simulate_once(INTACT, ModelParams(N=81, dp_tolerance=0.0))   # another outcome
    assert refine.estimate(fine, half, None) >= abs(fine.dp_norm - half.dp_norm)


def test_a_quarter_with_another_outcome_still_counts():
    """N = 21 breaks between contacts, 41 and 81 in the first and agree by accident (1.1e-3):
    the pair alone would estimate 7.2e-4 for an error of 3.3e-3 at N = 81."""
    case = Case(0.9577520049188499, 0.55, 20.0)
    q, h, f, fine = (simulate_once(case, ModelParams(N=N, dp_tolerance=0.0))
                     for N in (21, 41, 81, 321))
    assert refine.outcome(q) != refine.outcome(h) == refine.outcome(f) == refine.outcome(fine)
    # the run at 321 is within 1e-4 of the one at 641 (benchmarks/refine_replay.py), far
    # closer than the 3.3e-3 the estimate at 81 must cover
    assert refine.estimate(f, h, q) >= abs(f.dp_norm - fine.dp_norm)
    assert refine.estimate(f, h, None) < abs(f.dp_norm - fine.dp_norm)   # the pair alone


@pytest.mark.mpi
def test_the_cube_and_the_record_carry_error_n_and_flag(tmp_path):
    import json

    import xarray as xr
    from sweep_helpers import cli

    grid = tmp_path / "grid.toml"
    grid.write_text("[grid]\nv_in = [5.0, 20.0]\nD_t = [0.25, 0.3, 0.5]\nD_b = [0.6, 1.0, 1.2]\n")
    out = tmp_path / "cube.nc"
    p = cli(["run", "--grid", str(grid), "--out", str(out)], n=2)
    assert p.returncode == 0, p.stderr
    assert "error control: final N" in p.stdout and "dp_tolerance not met:" in p.stdout
    with xr.open_dataset(out) as ds:
        assert ds.attrs["option_dp_tolerance"] == ModelParams().dp_tolerance
        assert ds.attrs["option_N_max"] == ModelParams().N_max
        for name in ("dp_norm_error", "N", "dp_converged"):
            assert "long_name" in ds[name].attrs and "units" in ds[name].attrs, name
        assert ds["dp_converged"].dtype.kind == "i"
        sim = ds["status"].values <= 3
        excluded = ~sim
        assert excluded.any()                          # 1.2/0.25 > 4: outside the grid
        assert np.all(ds["dp_converged"].values[excluded] == -1)
        assert set(np.unique(ds["dp_converged"].values[sim])) <= {0, 1}
        assert np.all(np.isfinite(ds["dp_norm_error"].values[sim]))
        assert set(np.unique(ds["N"].values[sim])) <= set(refine.levels(ModelParams()))
        # one cell against the kernel called directly
        cell = ds.sel(v_in=20.0, D_b=1.0, D_t=0.3)
        r = simulate(Case(1.0, 0.3, 20.0))
        assert int(cell["N"]) == r.N and int(cell["dp_converged"]) == r.dp_converged
        assert float(cell["dp_norm_error"]) == r.dp_norm_error
        assert float(cell["dp_norm"]) == r.dp_norm
    p = cli(["case", "--D_b", "1.0", "--D_t", "0.3", "--v_in", "20", "--json"])
    d = json.loads(p.stdout)
    assert (d["N"], d["dp_converged"], d["dp_norm_error"]) == (r.N, r.dp_converged,
                                                             r.dp_norm_error)
    assert d["options"]["N"] == ModelParams().N      # the option, not the level reached
    p = cli(["case", "--D_b", "1.0", "--D_t", "0.3", "--v_in", "20", "--json",
             "--set", "dp_tolerance=off", "N=81"])
    d = json.loads(p.stdout)
    assert (d["N"], d["dp_converged"], d["dp_norm_error"]) == (81, -1, None)


def _reference_sample(n_per_part: int = 5):
    """Cases of the committed converged reference (benchmarks/reference.nc): the two named
    cases and the first ``n_per_part`` with a converged reference of the stratified sample
    and of each hard regime."""
    import xarray as xr
    with xr.open_dataset(ROOT / "benchmarks" / "reference.nc") as ds:
        ds = ds.load()
    picked, count = [], {}
    for k in range(ds.sizes["case"]):
        kind, name = str(ds["kind"].values[k]), str(ds["name"].values[k])
        if kind == "named":
            part = name
        elif kind == "regime":
            part = name[:2]
        elif kind == "sample":
            part = "sample"
        else:
            continue
        if not ds["ref_converged"].values[k] or count.get(part, 0) >= n_per_part:
            continue
        count[part] = count.get(part, 0) + 1
        picked.append((name, Case(float(ds["D_b"][k]), float(ds["D_t"][k]),
                                  float(ds["v_in"][k])),
                       float(ds["dp_norm_ref"][k]), float(ds["dp_norm_ref_error"][k])))
    return picked


@pytest.mark.slow
def test_the_estimate_is_honest_against_the_converged_reference():
    """The true error is at most the estimate for >= 95 % of the cases and never
    more than 3x it.  The true error is known to within the reference's own error estimate
    (N = 641, 1281, 2561 extrapolated), which is allowed for."""
    cases = _reference_sample()
    assert len(cases) >= 20
    ratios = []
    for name, case, ref, ref_err in cases:
        r = simulate(case, ModelParams(max_R_D=7.0))
        assert r.dp_converged == 1, name
        true = max(abs(r.dp_norm - ref) - ref_err, 0.0)
        ratios.append((true / r.dp_norm_error, name))
    covered = sum(q <= 1.0 for q, _ in ratios) / len(ratios)
    assert covered >= 0.95, sorted(ratios)[-3:]
    assert max(ratios)[0] <= 3.0, max(ratios)


# held-out cases (benchmarks/cases.py HOLDOUT) that N_multi = 161 accepted at N = 161 with
# an intact error above the 0.1 % target (0.14 % and 0.11 %): the reason N_multi is 321
HOLDOUT_MISSED_AT_161 = ("h034", "h038")


@pytest.mark.slow
def test_the_default_meets_the_intact_target_where_n_multi_161_did_not():
    """Against the held-out sample's converged reference (N = 641, 1281, 2561), the default
    brings both cases within 0.1 % (less the reference's own error), and N_multi = 161
    does not: the test tells the two defaults apart."""
    import xarray as xr
    with xr.open_dataset(ROOT / "benchmarks" / "holdout_reference.nc") as ds:
        ds = ds.load()
    names = [str(n) for n in ds["name"].values]
    for name in HOLDOUT_MISSED_AT_161:
        k = names.index(name)
        assert bool(ds["ref_converged"].values[k]) and str(ds["status"].values[k]) == "ok"
        case = Case(float(ds["D_b"][k]), float(ds["D_t"][k]), float(ds["v_in"][k]))
        ref, ref_err = float(ds["dp_norm_ref"][k]), float(ds["dp_norm_ref_error"][k])
        # on the explicit step the rule was chosen with (the implicit one's own step error
        # at N = 161 happens to take h038 to 0.094 %)
        now = simulate(case, ModelParams(max_R_D=7.0, stepping="explicit"))
        before = simulate(case, ModelParams(max_R_D=7.0, N_multi=161, stepping="explicit"))
        assert now.N >= 321 and before.N == 161, name
        assert abs(now.dp_norm - ref) + ref_err <= 1e-3 * ref, name
        assert abs(before.dp_norm - ref) - ref_err > 1e-3 * ref, name
