"""Converged reference of every benchmark case: benchmarks/reference.nc.

    python benchmarks/make_reference.py            # 162 cases, N = 641, 1281, 2561  (~7 min on 2 idle cores)
    python benchmarks/make_reference.py --quick    # 10 cases, N = 81, 161, 321    (~5 s)
    python benchmarks/make_reference.py --set holdout   # the 100 held-out cases (~5 min)
    python benchmarks/make_reference.py --set holdout2  # the second held-out sample, 100 cases
    python benchmarks/make_reference.py --set holdout3  # the third, likewise

Every case of ``cases.all_cases()`` is run at the default options except ``max_R_D = 7``
(so the hard cases run) and ``dt_safety = 0.5``, at three resolutions N; the finest is the
reference.  The printed table shows per case how dp_norm, t_c, F_max and M_max move between
the two finest levels (the reference's own uncertainty) and the observed convergence order
p = log2(|d_coarse| / |d_fine|) from the three levels.  Cases are spread over ``--jobs``
processes (timings are not the point here).

The file: one row per case (dimension ``case``), the finest level's D_b, D_t, v_in, status,
group ("" = no group), zone, dp_norm, t_c, F_max, M_max, M_Elast, energy_residual, ...; the
same quantities at every level in ``<name>_levels`` (case, level); attributes say how it was
made (levels, dt_safety, every option, group rule, git commit, date, command).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

import _common as C  # noqa: E402
import cases as K  # noqa: E402

FULL_LEVELS = (641, 1281, 2561)
QUICK_LEVELS = (81, 161, 321)
DT_SAFETY = 0.5
QUANTITIES = ("dp_norm", "t_c", "F_max", "M_max")
STORED = ("dp_norm", "t_c", "F_max", "M_max", "M_Elast", "M_Rupt", "v_out", "alpha_max",
          "w_mid_max", "energy_residual", "E_in", "dt", "wall_time")


def _run_one(task):
    """Worker: one (case, N).  Returns plain values (picklable)."""
    from kernel import simulate
    k, D_b, D_t, v_in, N, dt_safety = task
    from kernel import Case
    p = _reference_params(N, dt_safety)
    r = simulate(Case(D_b=D_b, D_t=D_t, v_in=v_in), p)
    out = {name: float(r.values[name]) for name in STORED}
    out.update(status=r.status, group=r.group or "", zone=int(r.zone),
               n_contacts=int(r.n_contacts), steps=int(r.steps),
               rupture_contact=int(r.rupture_contact))
    return k, N, out


def _reference_params(N, dt_safety):
    """One run at N on the uniform explicit chain (docs/model.md section 12: every other
    discretization is checked against it at fine resolution)."""
    return K.PARAMS.replace(N=N, dt_safety=dt_safety, dp_tolerance=0.0, stepping="explicit")


def _init_worker():
    from kernel import warm_up
    warm_up()


def compute(cases, levels, dt_safety, jobs):
    tasks = [(k, c.D_b, c.D_t, c.v_in, N, dt_safety) for k, c in enumerate(cases)
             for N in levels]
    tasks.sort(key=lambda t: -t[4])            # costly first: better load balance
    res: dict[tuple[int, int], dict] = {}
    if jobs <= 1:
        _init_worker()
        for t in tasks:
            k, N, out = _run_one(t)
            res[(k, N)] = out
    else:
        with ProcessPoolExecutor(max_workers=jobs, initializer=_init_worker) as ex:
            for k, N, out in ex.map(_run_one, tasks, chunksize=1):
                res[(k, N)] = out
    return res


def order(d_coarse: float, d_fine: float) -> float:
    if not (d_coarse and d_fine) or not (math.isfinite(d_coarse) and math.isfinite(d_fine)):
        return float("nan")
    return math.log2(abs(d_coarse) / abs(d_fine))


REF_TOL = 1e-4     # dp_norm: a reference whose own error estimate is above this is flagged


def extrapolate(d: list[float], same: bool) -> tuple[float, float, float]:
    """(reference value, its error estimate, order used) from dp_norm at three levels
    coarse to fine.  Richardson from the two finest with the observed order clipped to
    [1, 2] (the scheme is second order; events located to a step, such as a rupture or a
    contact's end, converge at first order); the error estimate is the extrapolation's
    distance from the finest run, at least half the two finest levels' difference.  When
    the outcome changes between levels or the differences change sign, no order can be
    observed: the finest run is the value and the full difference its error."""
    a, b, c = d
    if not all(math.isfinite(x) for x in d):
        return c, math.inf, float("nan")
    d1, d2 = b - a, c - b
    if not same or d1 * d2 <= 0 or d2 == 0:
        return c, abs(d2), float("nan")
    p = min(2.0, max(1.0, math.log2(abs(d1) / abs(d2))))
    ext = c + d2 / (2.0 ** p - 1.0)
    return ext, max(abs(ext - c), 0.5 * abs(d2)), p


def build_dataset(cases, levels, res, dt_safety, meta):
    import xarray as xr

    fine = levels[-1]
    n = len(cases)

    def col(name, N=fine):
        return np.array([res[(k, N)][name] for k in range(n)])

    data = {
        "name": ("case", np.array([c.name for c in cases], dtype=object)),
        "kind": ("case", np.array([c.kind for c in cases], dtype=object)),
        "D_b": ("case", np.array([c.D_b for c in cases]), {"units": "m"}),
        "D_t": ("case", np.array([c.D_t for c in cases]), {"units": "m"}),
        "v_in": ("case", np.array([c.v_in for c in cases]), {"units": "m s-1"}),
        "status": ("case", col("status").astype(object)),
        "group": ("case", col("group").astype(object),
                  {"long_name": "impact group A/B/C; empty string = no group"}),
        "zone": ("case", col("zone").astype(np.int32)),
        "n_contacts": ("case", col("n_contacts").astype(np.int32)),
        "rupture_contact": ("case", col("rupture_contact").astype(np.int32),
                            {"long_name": "contact during which the stem broke (0: between "
                             "contacts, -1: no rupture)"}),
        "steps": ("case", col("steps").astype(np.int64)),
    }
    units = {"t_c": "s", "F_max": "N", "M_max": "N m", "M_Elast": "N m", "M_Rupt": "N m",
             "v_out": "m s-1", "alpha_max": "m", "w_mid_max": "m", "E_in": "J", "dt": "s",
             "wall_time": "s", "dp_norm": "1", "energy_residual": "1"}
    for name in STORED:
        data[name] = ("case", col(name), {"units": units[name]})
    ext = [extrapolate([res[(k, N)]["dp_norm"] for N in levels[-3:]], _same(res, k, levels))
           for k in range(n)]
    data["dp_norm_ref"] = ("case", np.array([e[0] for e in ext]), {
        "units": "1", "long_name": "reference dp_norm: Richardson extrapolation of the two "
        "finest levels with the observed order clipped to [1, 2] (the finest run when no "
        "order can be observed); the accuracy benchmarks compare against this"})
    data["dp_norm_ref_error"] = ("case", np.array([e[1] for e in ext]), {
        "units": "1", "long_name": "error estimate of dp_norm_ref"})
    data["dp_norm_ref_order"] = ("case", np.array([e[2] for e in ext]), {
        "units": "1", "long_name": "order used for the extrapolation (NaN: none observed)"})
    data["ref_converged"] = ("case", np.array([int(e[1] <= REF_TOL and _same(res, k, levels))
                                               for k, e in enumerate(ext)], dtype=np.int8), {
        "long_name": f"1 = dp_norm_ref_error <= {REF_TOL:g} and status, group and zone the "
        "same at the three levels; 0 = the reference itself is not converged"})
    for name in QUANTITIES:
        data[f"{name}_levels"] = (("case", "level"),
                                  np.stack([col(name, N) for N in levels], axis=1),
                                  {"units": units[name],
                                   "long_name": f"{name} at each resolution N of 'level'"})
    for name in ("status", "group"):
        data[f"{name}_levels"] = (("case", "level"),
                                  np.stack([col(name, N).astype(object) for N in levels],
                                           axis=1))
    data["zone_levels"] = (("case", "level"),
                           np.stack([col("zone", N) for N in levels], axis=1).astype(np.int32))
    ds = xr.Dataset(data, coords={"case": np.arange(n), "level": np.array(levels)})
    opts = _reference_params(fine, dt_safety).as_dict()
    from kernel import GroupRule
    rule = GroupRule()
    attrs = {
        "title": "stemsweep benchmark reference (converged runs of benchmarks/cases.py)",
        "reference_N": fine,
        "levels_N": np.array(levels),
        "dt_safety": dt_safety,
        "git_commit": C.git_commit(),
        "date": C.now_iso(),
        "command": meta["command"],
        "machine": meta["machine"],
        "compute_wall_s": meta["wall"],
        "case_set": meta["case_set"],
        "sample_seed": K.SAMPLE_SEED,
    }
    for k, v in opts.items():
        attrs[f"option_{k}"] = str(v) if isinstance(v, bool) else v
    for k in rule.__dataclass_fields__:
        attrs[f"rule_{k}"] = getattr(rule, k)
    attrs["kernel_source_digest"] = meta["digest"]
    ds.attrs.update(attrs)
    return ds


def _same(res, k, levels) -> bool:
    f = res[(k, levels[-1])]
    return all(res[(k, N)][x] == f[x] for N in levels[-3:] for x in ("status", "group", "zone"))


def report(cases, levels, res) -> str:
    n1, n2, n3 = levels[-3:]
    rows = []
    worst = {q: {"ok": 0.0, "ruptured": 0.0} for q in QUANTITIES}
    changed, unconverged = [], []
    for k, c in enumerate(cases):
        a, b, f = res[(k, n1)], res[(k, n2)], res[(k, n3)]
        kind = "ruptured" if f["status"] == "ruptured" else "ok"
        d = {}
        for q in QUANTITIES:
            d[q] = C.rel_err(b[q], f[q])
            if math.isfinite(d[q]):
                worst[q][kind] = max(worst[q][kind], d[q])
        p_dp = order(a["dp_norm"] - b["dp_norm"], b["dp_norm"] - f["dp_norm"])
        same = all(res[(k, N)][x] == f[x] for N in levels[-2:] for x in ("status", "group",
                                                                          "zone"))
        if not same:
            changed.append(c.name)
        ref, ref_err, _ = extrapolate([res[(k, N)]["dp_norm"] for N in levels[-3:]],
                                      _same(res, k, levels))
        if not (ref_err <= REF_TOL and _same(res, k, levels)):
            unconverged.append(f"{c.name} ({ref_err:.1e})")
        rows.append([c.name, c.kind, f"{c.D_b:.4g}", f"{c.D_t:.3g}", f"{c.v_in:g}",
                     f["status"], f["group"] or "-", f["zone"], f"{f['dp_norm']:.6f}",
                     f"{ref:.6f}", f"{ref_err:.1e}",
                     f"{b['dp_norm'] - f['dp_norm']:+.2e}", C.fmt(d["dp_norm"], ".1e"),
                     C.fmt(p_dp, ".2f"), C.fmt(d["t_c"], ".1e"), C.fmt(d["F_max"], ".1e"),
                     C.fmt(d["M_max"], ".1e"), "yes" if same else "**no**",
                     f"{f['energy_residual']:.1e}", f"{f['wall_time']:.2f}"])
    head = ["case", "kind", "D_b m", "D_t m", "v_in m/s", f"status N={n3}", "group", "zone",
            f"dp_norm N={n3}", "dp_norm_ref", "ref error", f"dp(N={n2}) - dp(N={n3})", "rel", "order p",
            f"t_c rel {n2}/{n3}", f"F_max rel", f"M_max rel", "status/group/zone same",
            "energy resid", f"wall s N={n3}"]
    out = [C.md_table(head, rows), ""]
    srows = [[q, C.fmt(worst[q]["ok"], ".2e"), C.fmt(worst[q]["ruptured"], ".2e")]
             for q in QUANTITIES]
    out.append(f"Largest relative difference between N={n2} and N={n3} (the reference's "
               "uncertainty; the benchmarks cannot resolve errors below it):")
    out.append("")
    out.append(C.md_table(["quantity", "non-ruptured cases", "ruptured cases"], srows))
    dps = [C.rel_err(res[(k, n2)]["dp_norm"], res[(k, n3)]["dp_norm"])
           for k in range(len(cases)) if res[(k, n3)]["status"] != "ruptured"]
    out.append("")
    out.append(f"dp_norm, non-ruptured cases: median relative difference N={n2} vs N={n3} "
               f"{C.med(dps):.2e}, p99 {C.pct(dps, 99):.2e}, max {max(dps, default=float('nan')):.2e}.")
    out.append("Status, group and zone identical at the two finest levels for "
               f"{len(cases) - len(changed)}/{len(cases)} cases"
               + (f"; they differ for {', '.join(changed)}" if changed else "") + ".")
    out.append(f"Reference not converged (dp_norm_ref_error > {REF_TOL:g}, or status/group/"
               f"zone changing over N = {n1}, {n2}, {n3}): {len(unconverged)}/{len(cases)}"
               + (": " + ", ".join(unconverged) if unconverged else "") + ".")
    ps = [order(res[(k, n1)]["dp_norm"] - res[(k, n2)]["dp_norm"],
                res[(k, n2)]["dp_norm"] - res[(k, n3)]["dp_norm"]) for k in range(len(cases))]
    out.append(f"Observed order of dp_norm convergence (median over cases): "
               f"{C.med(ps):.2f} (2 expected for a second-order scheme; cases whose "
               "difference is at round-off give noisy orders).")
    return "\n".join(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="10 cases, N = 81, 161, 321, written to reference_quick.nc")
    ap.add_argument("--levels", type=lambda s: tuple(int(x) for x in s.split(",")),
                    help="resolutions N, comma separated, coarse to fine (default "
                         "641,1281,2561; quick 81,161,321)")
    ap.add_argument("--set", choices=("all", "holdout", "holdout2", "holdout3"), default="all",
                    help="all = the benchmark set (cases.all_cases, benchmarks/reference.nc); "
                         "holdout = the held-out sample (cases.holdout_cases, "
                         "benchmarks/holdout_reference.nc); holdout2 = the second held-out "
                         "sample (cases.holdout2_cases, benchmarks/holdout2_reference.nc)")
    ap.add_argument("--dt-safety", type=float, default=DT_SAFETY)
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                    help="worker processes (default: %(default)s)")
    ap.add_argument("--out", help="output file (default benchmarks/reference.nc, quick: "
                                  "benchmarks/reference_quick.nc)")
    args = ap.parse_args(argv)
    levels = args.levels or (QUICK_LEVELS if args.quick else FULL_LEVELS)
    if len(levels) < 3 or list(levels) != sorted(levels):
        ap.error("--levels: at least three ascending values")
    if args.quick and args.set != "all":
        ap.error(f"--quick is a subset of the benchmark set: not with --set {args.set}")
    name = "reference_quick" if args.quick else \
        ("reference" if args.set == "all" else f"{args.set}_reference")
    cases = K.quick_cases() if args.quick else \
        {"all": K.all_cases, "holdout": K.holdout_cases,
         "holdout2": K.holdout2_cases, "holdout3": K.holdout3_cases}[args.set]()
    out = Path(args.out) if args.out else C.HERE / f"{name}.nc"

    digest0 = C.kernel_digest()
    head = C.machine_block("Benchmark reference: convergence of the benchmark cases")
    print(head)
    print(f"- {len(cases)} cases, N = {', '.join(map(str, levels))}, dt_safety "
          f"{args.dt_safety}, other options default except max_R_D = 7; "
          f"{args.jobs} worker process(es)")
    print()
    t0 = time.perf_counter()
    res = compute(cases, levels, args.dt_safety, args.jobs)
    wall = time.perf_counter() - t0
    text = report(cases, levels, res)
    warn = C.digest_warning(digest0)
    if warn:
        text += "\n\n" + warn
    print(text)
    print()
    print(f"Computed in {wall:.1f} s.")
    ds = build_dataset(cases, levels, res, args.dt_safety, {
        "command": "python " + " ".join([sys.argv[0]] + sys.argv[1:]),
        "machine": C.cpu_model(), "wall": wall,
        "case_set": "quick_cases" if args.quick else f"{args.set}_cases", "digest": digest0})
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp.nc")
    ds.to_netcdf(tmp)
    os.replace(tmp, out)
    print(f"Wrote {out} ({out.stat().st_size / 1024:.0f} kB).")
    md = C.RESULTS / f"{out.stem}.md"
    md.parent.mkdir(parents=True, exist_ok=True)
    md.write_text(head + "\n\n" + text + f"\n\nComputed in {wall:.1f} s; wrote {out.name}.\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
