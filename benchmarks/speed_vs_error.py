"""Speed against error of the error-control tolerance, over the benchmark case set.

    python benchmarks/speed_vs_error.py                 # 9 settings x 162 cases (~5-10 min on 2 idle cores)
    python benchmarks/speed_vs_error.py --quick         # 4 settings x 10 cases (~10 s)
    python benchmarks/speed_vs_error.py --reference FILE
    python benchmarks/speed_vs_error.py --set holdout   # the held-out sample (its own reference)
    python benchmarks/speed_vs_error.py --set holdout2  # the second held-out sample (likewise)
    python benchmarks/speed_vs_error.py --set holdout3  # the third (likewise)

The knob is ``dp_tolerance`` (kernel/refine.py): each tolerance row runs every case with
error control from the default starting N up to N_max; fixed-N rows (error control off)
give the context.  For every case of the reference file (``make_reference.py``): the warm
wall time of one ``simulate()`` call (every run of the case included; kernel compiled
first; median of ``--repeats`` calls when a call takes < 1 s), and against the reference's
extrapolated dp_norm (``dp_norm_ref``):

* intact stems (status ok in the reference): relative dp_norm error, p99 and largest;
* stems broken in the first contact (reference ``rupture_contact`` = 1): absolute error;
* status, group and zone identical to the reference;
* the estimator (tolerance rows): coverage = share of cases whose error against the
  reference is at most ``dp_norm_error`` + the reference's own error estimate, and the
  largest (error - reference error) / estimate; the N each case ended with, and how many
  did not meet the tolerance.

The targets are checked on the cases whose reference is converged (``ref_converged``: its
own error <= 1e-4 and the same outcome over its levels); the others are reported apart,
since an error below their reference's uncertainty cannot be measured.

Summaries are over the grid cases (the rebuilt sample: stratified sample + hard regimes +
the two named cases; the targets are checked on it), and over the fixed reference + hard
cases.  Outputs: the report on stdout and in benchmarks/results/speed_vs_error.md, per-case
rows in benchmarks/results/speed_vs_error_cases.csv, the figure
docs/figures/speed_vs_error.png (quick mode: ..._quick files under benchmarks/results/).
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

import _common as C  # noqa: E402
import cases as K  # noqa: E402

TARGET_INTACT_P99 = 1e-3     # relative dp_norm error, intact stems (the accuracy target)
TARGET_RUPT_P99 = 2e-3       # absolute dp_norm error, first-contact ruptures (the target)
REPEATS = 1
FIXED_N = (41, 81, 161, 321)
TOLERANCES = (6e-3, 4e-3, 2e-3, 1e-3)


@dataclass(frozen=True)
class Setting:
    label: str
    family: str             # "fixed N" | "tolerance"
    overrides: tuple        # ((name, value), ...)

    @property
    def params(self):
        return K.PARAMS.replace(**dict(self.overrides))

    @property
    def is_default(self) -> bool:
        return not self.overrides


def settings(quick: bool) -> list[Setting]:
    from kernel import ModelParams
    dflt = ModelParams().dp_tolerance
    out = [Setting(f"off, N={N}" + (" (605acad default)" if N == 81 else ""), "fixed N",
                   (("N", N), ("dp_tolerance", 0.0)))
           for N in ((41, 81) if quick else FIXED_N)]
    for tol in ((2e-3, dflt) if quick else sorted(set(TOLERANCES) | {dflt}, reverse=True)):
        out.append(Setting(f"tol {tol:g}" + (" (default)" if tol == dflt else ""),
                           "tolerance", () if tol == dflt else (("dp_tolerance", tol),)))
    return out


# ----------------------------------------------------------------------------- reference
def load_reference(path: Path):
    import xarray as xr
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    if "dp_norm_ref" not in ds:
        raise SystemExit(f"{path}: no dp_norm_ref (made by an older make_reference.py): "
                         "rerun it")
    known = K.by_name()
    rows = []
    for k in range(ds.sizes["case"]):
        name = str(ds["name"].values[k])
        bc = known.get(name)
        if bc is None or (bc.D_b, bc.D_t, bc.v_in) != (float(ds["D_b"][k]), float(ds["D_t"][k]),
                                                      float(ds["v_in"][k])):
            raise SystemExit(f"{path}: case {name} is not the one of cases.py (the set "
                             "changed?): rerun make_reference.py")
        rows.append({
            "bc": bc, "status": str(ds["status"].values[k]), "group": str(ds["group"].values[k]),
            "zone": int(ds["zone"].values[k]),
            "rupture_contact": int(ds["rupture_contact"].values[k]),
            "dp_norm": float(ds["dp_norm_ref"].values[k]),
            "ref_error": float(ds["dp_norm_ref_error"].values[k]),
            "ref_converged": bool(ds["ref_converged"].values[k]),
            "M_max": float(ds["M_max"].values[k]), "M_Rupt": float(ds["M_Rupt"].values[k]),
            "w_mid_max": float(ds["w_mid_max"].values[k]),
        })
    return rows, dict(ds.attrs)


def regime(ref) -> str:
    """intact | first_rupt | other_rupt, from the reference."""
    if ref["status"] == "ok":
        return "intact"
    if ref["status"] == "ruptured" and ref["rupture_contact"] == 1:
        return "first_rupt"
    return "other_rupt"


# ----------------------------------------------------------------------------- measure
def measure_all(settings: list[Setting], refs, repeats: int) -> list[list[dict]]:
    """Rows of every setting on every case, the settings interleaved case by case (a drift
    of the machine's speed affects all settings alike)."""
    rows: list[list[dict]] = [[] for _ in settings]
    for n, ref in enumerate(refs):
        for k, st in enumerate(settings):
            rows[k].append(measure_one(st, ref, repeats))
        if (n + 1) % 20 == 0:
            print(f"  {n + 1}/{len(refs)} cases", file=sys.stderr, flush=True)
    return rows


def measure_one(setting: Setting, ref, repeats: int) -> dict:
    from kernel import simulate
    p = setting.params
    case = ref["bc"].case
    try:
        t, r, n = C.timed_median(lambda: simulate(case, p), repeats)
    except Exception as e:  # a failed setting is a result, not a crash
        return {"ref": ref, "failed": f"{type(e).__name__}: {e}", "time": float("nan")}
    return row(ref, r, t, n)


def row(ref, r, t: float, n: int) -> dict:
    """The summary row of result ``r`` of case ``ref`` that took ``t`` s in ``n`` calls."""
    dp = float(r.dp_norm)
    true = abs(dp - ref["dp_norm"])
    return {"ref": ref, "failed": "", "time": t, "runs": n, "N": int(r.N),
            "status": r.status, "group": r.group or "", "zone": int(r.zone), "dp_norm": dp,
            "est": float(r.dp_norm_error), "converged": int(r.dp_converged), "abs": true,
            "rel": true / abs(ref["dp_norm"]) if ref["dp_norm"] else float("nan"),
            # the free stem's outputs, against the reference run's own (its finest level)
            "M_rel": abs(r.values["M_max"] - ref["M_max"]) / ref["M_max"],
            "w_rel": abs(r.values["w_mid_max"] - ref["w_mid_max"]) / abs(ref["w_mid_max"]),
            "agree": (r.status, r.group or "", int(r.zone)) == (ref["status"], ref["group"],
                                                              ref["zone"])}


def summarize(rows) -> dict:
    ok = [r for r in rows if not r["failed"]]
    intact = [r["rel"] for r in ok if regime(r["ref"]) == "intact"]
    first = [r["abs"] for r in ok if regime(r["ref"]) == "first_rupt"]
    other = [r["abs"] for r in ok if regime(r["ref"]) == "other_rupt"]
    # the true error is known only to within the reference's own error: a case is covered
    # when |dp - ref| <= estimate + ref_error; the ratio counts what exceeds ref_error
    est = [(max(r["abs"] - r["ref"]["ref_error"], 0.0), r["est"]) for r in ok
           if math.isfinite(r["est"])]
    n = len(rows)
    s = {"n": n, "failed": n - len(ok),
         "intact_p99": C.pct(intact, 99), "intact_max": max(intact, default=float("nan")),
         "intact_med": C.med(intact), "n_intact": len(intact),
         "M_p99": C.pct([r["M_rel"] for r in ok if regime(r["ref"]) == "intact"], 99),
         "w_p99": C.pct([r["w_rel"] for r in ok if regime(r["ref"]) == "intact"], 99),
         "first_p99": C.pct(first, 99), "first_max": max(first, default=float("nan")),
         "n_first": len(first), "other_p99": C.pct(other, 99), "n_other": len(other),
         "agree": sum(r["agree"] for r in ok), "total": sum(r["time"] for r in ok),
         "N": Counter(r["N"] for r in ok),
         "not_met": sum(r["converged"] == 0 for r in ok),
         "coverage": (sum(t <= e for t, e in est) / len(est)) if est else float("nan"),
         "ratio_max": max((t / e if e > 0 else math.inf for t, e in est),
                          default=float("nan"))}
    s["per_case"] = s["total"] / len(ok) if ok else float("nan")
    s["pass"] = (s["intact_p99"] <= TARGET_INTACT_P99 and s["first_p99"] <= TARGET_RUPT_P99
                 and s["agree"] == n)
    return s


def pct_s(x: float) -> str:
    return C.fmt(100 * x, ".3g") + " %" if math.isfinite(x) else "n/a"


def n_dist(c: Counter) -> str:
    return ", ".join(f"{N}: {c[N]}" for N in sorted(c))


# ----------------------------------------------------------------------------- figure
def figure(results, path: Path, title: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10.0, 4.4), dpi=90)
    panels = (("intact_p99", TARGET_INTACT_P99, "p99 relative dp_norm error,\nintact stems"),
              ("first_p99", TARGET_RUPT_P99, "p99 absolute dp_norm error,\nfirst-contact "
               "ruptures"))
    style = {"fixed N": ("s", "C0", "error control off, fixed N"),
             "tolerance": ("o", "C3", "error control, dp_tolerance"),
             "other": ("D", "C2", "error control, other discretizations (--with)")}

    def family(st) -> str:
        # a setting that changes more than the tolerance is a point of its own, not a
        # point of the tolerance's curve
        if st.family == "tolerance" and any(k != "dp_tolerance" for k, _ in st.overrides):
            return "other"
        return st.family

    for ax, (key, target, ylabel) in zip(axes, panels):
        for fam, (m, c, lab) in style.items():
            pts = [(s["grid"]["per_case"] * 1e3, max(s["grid"][key], 1e-6), st)
                   for st, s in results if family(st) == fam
                   and math.isfinite(s["grid"][key])]
            if not pts:
                continue
            pts.sort(key=lambda q: q[0])
            ax.loglog([q[0] for q in pts], [q[1] for q in pts], m + ("" if fam == "other"
                                                                     else "-"),
                      color=c, ms=6, lw=0.8, label=lab)
            for x, y, st in pts:
                text = st.label.replace(" (605acad default)", "*").replace(" (default)", "*")
                ax.annotate(text.replace("off, ", ""), (x, y), textcoords="offset points",
                            xytext=(5, 4), fontsize=6.5, color=c)
                if st.is_default:
                    ax.loglog(x, y, "o", mfc="none", mec="red", ms=15, mew=1.6)
        ax.axhline(target, color="red", lw=0.8, ls=":", label=f"target {target:g}")
        ax.set_xlabel("time per case [ms] (warm, one process, mean)")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", lw=0.3, alpha=0.5)
        ax.legend(fontsize=7)
    fig.suptitle(title + "  (* = default; red circle: the default tolerance)", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    try:  # shrink to a palette PNG when Pillow is there
        from PIL import Image
        im = Image.open(path).convert("RGB").quantize(colors=64)
        im.save(path, optimize=True)
    except Exception:
        pass


# ----------------------------------------------------------------------------- report
def main_table(results, key: str) -> str:
    head = ["setting", "ms/case", "x off N=81", "intact p99 rel", "intact max rel",
            "first-contact rupture p99 abs", "... max abs", "other ruptures p99 abs",
            "status/group/zone agree", "estimate coverage", "max true/estimate",
            "final N (cases)", "tolerance not met", "intact M_max p99 rel",
            "intact w_mid_max p99 rel", "targets"]
    base = next((s[key]["per_case"] for st, s in results if "605acad" in st.label),
                float("nan"))
    rows = []
    for st, summ in results:
        s = summ[key]
        ctl = st.family == "tolerance"
        rows.append([("**" + st.label + "**") if st.is_default else st.label,
                     C.fmt(s["per_case"] * 1e3, ".3g"), C.fmt(s["per_case"] / base, ".2f"),
                     pct_s(s["intact_p99"]), pct_s(s["intact_max"]),
                     C.fmt(s["first_p99"], ".2e"), C.fmt(s["first_max"], ".2e"),
                     C.fmt(s["other_p99"], ".2e"), f"{s['agree']}/{s['n']}",
                     pct_s(s["coverage"]) if ctl else "-",
                     C.fmt(s["ratio_max"], ".2f") if ctl else "-", n_dist(s["N"]),
                     str(s["not_met"]) if ctl else "-", pct_s(s["M_p99"]), pct_s(s["w_p99"]),
                     "pass" if s["pass"] else "**fail**"])
    return C.md_table(head, rows)


def _relative(path) -> str:
    """``path`` from the repository root when inside it: a report names no machine's paths."""
    try:
        return str(Path(path).resolve().relative_to(C.ROOT))
    except ValueError:
        return str(path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="4 settings, the 10 quick cases; ..._quick outputs")
    ap.add_argument("--set", choices=("all", "holdout", "holdout2", "holdout3"), default="all",
                    help="all = the benchmark set; holdout = the held-out sample of the "
                         "default grid (cases.HOLDOUT, drawn after the defaults were chosen; "
                         "reference benchmarks/holdout_reference.nc), outputs "
                         "..._holdout; holdout2 = the second held-out sample (cases.HOLDOUT2, "
                         "drawn after the discretization was chosen; reference "
                         "benchmarks/holdout2_reference.nc), outputs ..._holdout2; holdout3 "
                         "= the third (cases.HOLDOUT3, drawn after the implicit bending step "
                         "was chosen), outputs ..._holdout3")
    ap.add_argument("--reference", type=Path,
                    help="reference file (default benchmarks/reference.nc; quick: "
                         "benchmarks/reference_quick.nc)")
    ap.add_argument("--repeats", type=int, default=REPEATS,
                    help="calls per case under 1 s, median (default %(default)s)")
    ap.add_argument("--figure", type=Path, help="figure path (default "
                    "docs/figures/speed_vs_error.png; quick: benchmarks/results/"
                    "speed_vs_error_quick.png)")
    ap.add_argument("--with", dest="extra", action="append", default=[],
                    metavar="LABEL:NAME=VALUE,...",
                    help="one more setting (error control on, at the default tolerance unless "
                         "set), e.g. 'graded:chain=graded,grading_ratio=4'; repeatable")
    ap.add_argument("--lean", action="store_true",
                    help="only the default setting and the --with ones (no fixed-N or other "
                         "tolerance rows); outputs ..._lean")
    args = ap.parse_args(argv)
    if args.quick and args.set != "all":
        ap.error(f"--quick is a subset of the benchmark set: not with --set {args.set}")
    ref_path = args.reference or C.HERE / ("reference_quick.nc" if args.quick else
                                           "reference.nc" if args.set == "all" else
                                           f"{args.set}_reference.nc")
    if not ref_path.exists():
        raise SystemExit(f"{ref_path} not found: run benchmarks/make_reference.py"
                         + (" --quick" if args.quick else "") + " first")
    suffix = "_quick" if args.quick else ("" if args.set == "all" else f"_{args.set}")
    suffix += "_lean" if args.lean else ""
    fig_path = args.figure or (C.RESULTS / f"speed_vs_error{suffix}.png" if suffix
                               else C.ROOT / "docs" / "figures" / "speed_vs_error.png")

    refs, rattrs = load_reference(ref_path)
    grid_kinds = {"sample", "regime", "named", "holdout", "holdout2", "holdout3"}
    grid = [r for r in refs if r["bc"].kind in grid_kinds]
    fixed = [r for r in refs if r["bc"].kind not in grid_kinds]
    from kernel import ModelParams, warm_up
    digest0 = C.kernel_digest()
    head = C.machine_block("Speed against error of the error-control tolerance")
    t_compile = warm_up()
    st_list = settings(args.quick)
    if args.lean:
        st_list = [st for st in st_list if st.is_default]
    for spec in args.extra:
        label, _, opts = spec.partition(":")
        from kernel.params import parse_value
        over = tuple((k, parse_value(ModelParams, k, v)) for k, v in
                     (kv.split("=", 1) for kv in opts.split(",") if kv))
        st_list.append(Setting(label, "tolerance", over))
    d = ModelParams()
    unconv = [r["bc"].name for r in refs if not r["ref_converged"]]
    lines = [head,
             f"- reference: {ref_path.name}, N = {list(rattrs.get('levels_N', []))}, dt_safety "
             f"{rattrs.get('dt_safety')}, dp_norm_ref = Richardson extrapolation of the two "
             f"finest levels; git {rattrs.get('git_commit')}, made {rattrs.get('date')}; "
             f"kernel source digest of the reference {rattrs.get('kernel_source_digest')}"
             + ("" if rattrs.get("kernel_source_digest") == digest0 else
                " (differs from this kernel's: fine if only non-numerical kernel files "
                "changed, else rerun make_reference.py)"),
             f"- reference not converged (own error > 1e-4 or outcome changing over its "
             f"levels): {len(unconv)} case(s)" + (f": {', '.join(unconv)}" if unconv else ""),
             f"- cases: {len(grid)} grid cases ("
             + ("sample + hard regimes + named" if args.set == "all" else "held out")
             + ": "
             f"{sum(regime(r) == 'intact' for r in grid)} intact, "
             f"{sum(regime(r) == 'first_rupt' for r in grid)} first-contact ruptures, "
             f"{sum(regime(r) == 'other_rupt' for r in grid)} other ruptures in the "
             f"reference), {len(fixed)} reference + hard cases; base options "
             "ModelParams(max_R_D=7)",
             f"- error control: start N = {d.N} (companions {(d.N - 1) // 2 + 1} and "
             f"{(d.N - 1) // 4 + 1}), N_max = {d.N_max}; the default tolerance is "
             f"{d.dp_tolerance:g}",
             f"- timing: settings interleaved case by case; warm (kernel loaded in "
             f"{t_compile:.2f} s before), one process, perf_counter around each simulate() "
             f"call (every run of the case), median of {args.repeats} call(s) for calls "
             "under 1 s; time per case = total / cases",
             ""]
    print("\n".join(lines), flush=True)

    t0 = time.perf_counter()
    results, all_rows = [], []
    for st, rows in zip(st_list, measure_all(st_list, refs, args.repeats)):
        g = [r for r in rows if r["ref"]["bc"].kind in grid_kinds]
        f = [r for r in rows if r["ref"]["bc"].kind not in grid_kinds]
        results.append((st, {"grid": summarize([r for r in g if r["ref"]["ref_converged"]]),
                             "unconverged": summarize([r for r in g
                                                       if not r["ref"]["ref_converged"]]),
                             "fixed": summarize(f)}))
        all_rows.append((st, rows))
    elapsed = time.perf_counter() - t0

    n_conv = sum(r["ref_converged"] for r in grid)
    what = {"all": "the rebuilt sample",
            "holdout": "the held-out sample, drawn after the defaults were chosen",
            "holdout2": "the second held-out sample, drawn after the discretization was "
                        "chosen",
            "holdout3": "the third held-out sample, drawn after the implicit bending step "
                        "was chosen"}[args.set]
    out = [f"## Grid cases ({what}) with a converged reference: time and error "
           "per setting", "",
           f"{n_conv} of the {len(grid)} grid cases.  Errors against the reference's dp_norm_ref; intact: relative, "
           "ruptures: absolute (dp_norm units); targets: intact p99 <= 0.1 %, "
           "first-contact ruptures p99 <= 0.002, status, group and zone identical to the "
           "reference for every case.  With ~50 cases per class p99 is close to the "
           "largest error.  Coverage: share of the cases whose error against the reference, "
           "less the reference's own error estimate, is at most their dp_norm_error.", "",
           main_table(results, "grid"), "",
           f"## Grid cases whose reference is not converged ({len(grid) - n_conv})", "",
           "All of them impacts with two or more contacts whose dp_norm still moves by "
           "1e-4 .. 1.5e-3 between N = 641 and 1281: errors and coverage here are "
           "against a reference that is itself uncertain by that much (its error is "
           "allowed for in the coverage).", "",
           main_table(results, "unconverged"), "",
           "## Reference and hard cases", "",
           "The same settings on " + ", ".join(r["bc"].name for r in fixed)
           + " (deliberately extreme, some outside the grid's D_b/D_t <= 4; not part of the "
           "targets).", "", main_table(results, "fixed"), ""]
    # per regime at the default
    dflt_rows = next(rows for st, rows in all_rows if st.is_default)
    out += ["## The default tolerance, per part of the set (every case, converged "
            "reference or not)", ""]
    prow = []
    for part in ("sample", "near_rupt", "yield_multi", "first_rupt", "named", "hard",
                 "reference", "intact_multi", "any"):
        sel = [r for r in dflt_rows if not r["failed"] and _part(r["ref"]["bc"]) == part]
        if not sel:
            continue
        s = summarize(sel)
        prow.append([part, s["n"], C.fmt(s["per_case"] * 1e3, ".3g"), pct_s(s["intact_p99"]),
                     pct_s(s["intact_max"]), C.fmt(s["first_p99"], ".2e"),
                     f"{s['agree']}/{s['n']}", pct_s(s["coverage"]),
                     C.fmt(s["ratio_max"], ".2f"), n_dist(s["N"]), s["not_met"]])
    out.append(C.md_table(["part", "cases", "ms/case", "intact p99 rel", "intact max rel",
                           "first-rupt p99 abs", "agree", "coverage", "max true/est",
                           "final N", "not met"], prow))
    out += ["", "## The two named cases", ""]
    nrows = []
    for st, rows in all_rows:
        for r in rows:
            if r["ref"]["bc"].kind == "named" and not r["failed"]:
                nrows.append([st.label, r["ref"]["bc"].name, f"{r['dp_norm']:.5f}",
                              f"{r['ref']['dp_norm']:.5f}", C.fmt(r["abs"], ".1e"),
                              C.fmt(r["est"], ".1e"), r["N"], r["status"]])
    out.append(C.md_table(["setting", "case", "dp_norm", "reference", "|error|",
                           "dp_norm_error", "final N", "status"], nrows))
    out += ["", "## Disagreements with the reference (status/group/zone) and estimates "
            "exceeded", ""]
    drows = []
    for st, rows in all_rows:
        for r in rows:
            ref = r["ref"]
            if r["failed"]:
                drows.append([st.label, ref["bc"].name, "failed", r["failed"], "", "", ""])
                continue
            over = math.isfinite(r["est"]) and r["abs"] - ref["ref_error"] > r["est"]
            if r["agree"] and not over:
                continue
            drows.append([st.label, ref["bc"].name,
                          f"{ref['status']}/{ref['group'] or '-'}/{ref['zone']}",
                          f"{r['status']}/{r['group'] or '-'}/{r['zone']}",
                          f"{ref['M_max'] / ref['M_Rupt']:.4f}", C.fmt(r["abs"], ".1e"),
                          C.fmt(r["est"], ".1e") + (" (exceeded)" if over else ""),
                          C.fmt(ref["ref_error"], ".1e")])
    out.append("Exceeded: |dp error| - reference error > dp_norm_error.")
    out.append("")
    out.append(C.md_table(["setting", "case", "reference", "setting's", "ref M_max/M_Rupt",
                           "|dp error|", "dp_norm_error", "reference error"], drows)
               if drows else "None.")
    passing = [(st, s["grid"]) for st, s in results if s["grid"]["pass"]]
    out.append("")
    if passing:
        st, s = min(passing, key=lambda x: x[1]["per_case"])
        out.append(f"Fastest setting meeting the targets on the grid cases: **{st.label}**, "
                   f"{s['per_case'] * 1e3:.3g} ms/case.")
    else:
        out.append("No setting meets all the targets on the grid cases.")
    out += ["", f"Measured in {elapsed:.0f} s.  Figure: {_relative(fig_path)}."]
    C.publish("\n".join(lines), out, digest0, f"speed_vs_error{suffix}")

    with open(C.RESULTS / f"speed_vs_error{suffix}_cases.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["setting", "case", "kind", "time_s", "runs", "N", "status", "group", "zone",
                    "ref_status", "ref_group", "ref_zone", "dp_norm", "ref_dp_norm",
                    "abs_error", "dp_norm_error", "dp_converged", "failed"])
        for st, rows in all_rows:
            for r in rows:
                ref, g = r["ref"], r.get
                w.writerow([st.label, ref["bc"].name, ref["bc"].kind, g("time"), g("runs"),
                            g("N"), g("status"), g("group"), g("zone"), ref["status"],
                            ref["group"], ref["zone"], g("dp_norm"), ref["dp_norm"], g("abs"),
                            g("est"), g("converged"), r["failed"]])
    figure(results, fig_path, f"stemsweep: time against error ({C.cpu_model()}; "
           f"{'QUICK, ' if args.quick else ''}{n_conv} grid cases with a converged "
           "reference)")
    print(f"(figure {_relative(fig_path)}: {fig_path.stat().st_size / 1024:.0f} kB)")
    return 0


def _part(bc) -> str:
    if bc.kind in ("regime", "holdout", "holdout2", "holdout3"):
        return bc.note.split(", ")[-1]
    return bc.kind


if __name__ == "__main__":
    raise SystemExit(main())
