"""Speed against error of the model's numerical settings, over the benchmark case set.

    python benchmarks/speed_vs_error.py                 # 19 settings x 70 cases (~1-3 min on 2 idle cores)
    python benchmarks/speed_vs_error.py --quick         # 9 settings x 10 cases, 1 repeat (~5 s)
    python benchmarks/speed_vs_error.py --reference FILE

Each setting is the default (N = 81, dt_safety 0.9, damping implicit, moment_estimate midspan,
symmetry half) with one or two options changed.  For every case of the reference file
(``make_reference.py``): the warm time of one ``simulate()`` call (kernel compiled first;
median of 3 calls when a call takes < 1 s), and the errors against the reference:
relative error of dp_norm, t_c, F_max, M_max, and whether status, group and zone agree.

Summaries are over the 60-case grid sample (the representative set; the targets are checked
on it), and separately over the 10 fixed reference + hard cases.  Outputs: the markdown
report on stdout and in benchmarks/results/speed_vs_error.md, per-case rows in
benchmarks/results/speed_vs_error_cases.csv, and the figure docs/figures/speed_vs_error.png
(quick mode: ..._quick files under benchmarks/results/, docs/ untouched).
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

import _common as C  # noqa: E402
import cases as K  # noqa: E402

TARGET_DP_P99 = 5e-3        # p99 relative error of dp_norm, non-ruptured cases
TARGET_AGREE = 0.99         # share of cases with group and zone identical to the reference
TARGET_ENERGY = 1e-4        # energy residual / impact energy
REPEATS = 3
BORDERLINE = 5e-3           # |M_max/M_Elast - 1| of the reference below this: zone borderline
DEFAULT = {}                # the default setting: no override


@dataclass(frozen=True)
class Setting:
    label: str
    family: str             # for the figure's markers
    overrides: tuple        # ((name, value), ...)

    @property
    def params(self):
        return K.PARAMS.replace(**dict(self.overrides))

    @property
    def is_default(self) -> bool:
        return not self.overrides


def _s(label, family, **ov) -> Setting:
    return Setting(label, family, tuple(sorted(ov.items())))


def settings(quick: bool) -> list[Setting]:
    Ns = (11, 21, 41, 81) if quick else (11, 21, 41, 81, 161, 321)
    Nc = (41, 81) if quick else Ns
    out = []
    for N in Ns:
        out.append(_s("default (N=81)", "N") if N == 81 else _s(f"N={N}", "N", N=N))
    for N in Nc:
        out.append(_s(f"connections N={N}", "connections", N=N, moment_estimate="connections"))
    for dts in ((0.5,) if quick else (0.5, 0.25)):
        out.append(_s(f"dt_safety={dts}", "dt_safety", dt_safety=dts))
    if not quick:
        out.append(_s("N=41 dt_safety=0.5", "dt_safety", N=41, dt_safety=0.5))
        out.append(_s("N=161 dt_safety=0.5", "dt_safety", N=161, dt_safety=0.5))
    out.append(_s("damping=explicit", "damping", damping="explicit"))
    if not quick:
        out.append(_s("explicit N=41", "damping", N=41, damping="explicit"))
    out.append(_s("symmetry=full", "symmetry", symmetry="full"))
    return out


# ----------------------------------------------------------------------------- reference
def load_reference(path: Path):
    import xarray as xr
    with xr.open_dataset(path) as ds:
        ds = ds.load()
    known = K.by_name()
    rows = []
    for k in range(ds.sizes["case"]):
        name = str(ds["name"].values[k])
        bc = known.get(name)
        if bc is None or (bc.D_b, bc.D_t, bc.v_in) != (float(ds["D_b"][k]), float(ds["D_t"][k]),
                                                      float(ds["v_in"][k])):
            raise SystemExit(f"{path}: case {name} is not the one of cases.py (the frozen set "
                             "changed?): rerun make_reference.py")
        lv = ds["dp_norm_levels"].values[k]
        rows.append({
            "bc": bc, "status": str(ds["status"].values[k]), "group": str(ds["group"].values[k]),
            "zone": int(ds["zone"].values[k]),
            **{q: float(ds[q].values[k]) for q in ("dp_norm", "t_c", "F_max", "M_max",
                                                   "M_Elast")},
            "dp_unc": C.rel_err(lv[-2], lv[-1]),
        })
    return rows, dict(ds.attrs)


# ----------------------------------------------------------------------------- measure
def measure_all(settings: list[Setting], refs, repeats: int) -> list[list[dict]]:
    """Rows of every setting on every case.  The settings are interleaved case by case
    (each case runs every setting back to back), so a drift of the machine's speed during
    the run (another process, the clock) affects all settings alike and the ratios between
    settings stay fair; timed one setting after the other, they did not."""
    rows: list[list[dict]] = [[] for _ in settings]
    for ref in refs:
        for k, st in enumerate(settings):
            rows[k].append(measure_one(st, ref, repeats))
    return rows


def measure_one(setting: Setting, ref, repeats: int) -> dict:
    from kernel import simulate
    p = setting.params
    case = ref["bc"].case
    try:
        t, r, n = C.timed_median(lambda: simulate(case, p), repeats)
    except Exception as e:  # a failed setting is a result, not a crash
        return {"ref": ref, "failed": f"{type(e).__name__}: {e}", "time": float("nan")}
    row = {"ref": ref, "failed": "", "time": t, "loop": r.wall_time, "runs": n,
           "status": r.status, "group": r.group or "", "zone": int(r.zone),
           "energy_residual": float(r.energy_residual), "steps": int(r.steps)}
    for q in ("dp_norm", "t_c", "F_max", "M_max"):
        row[q] = float(r.values[q])
        row[f"e_{q}"] = C.rel_err(row[q], ref[q])
    row["group_ok"] = row["group"] == ref["group"]
    row["zone_ok"] = row["zone"] == ref["zone"]
    row["status_ok"] = row["status"] == ref["status"]
    return row


def summarize(rows):
    ok = [r for r in rows if not r["failed"]]
    nonr = [r for r in ok if r["ref"]["status"] != "ruptured"]
    rupt = [r for r in ok if r["ref"]["status"] == "ruptured"]
    n = len(rows)
    s = {
        "n": n, "failed": n - len(ok),
        "dp_med": C.med(r["e_dp_norm"] for r in nonr),
        "dp_p99": C.pct((r["e_dp_norm"] for r in nonr), 99),
        "dp_p99_rupt": C.pct((r["e_dp_norm"] for r in rupt), 99),
        "group": sum(r["group_ok"] for r in ok) / n if n else float("nan"),
        "zone": sum(r["zone_ok"] for r in ok) / n if n else float("nan"),
        "zone_nb": _share([r["zone_ok"] for r in ok if not _borderline(r["ref"])]),
        "status": sum(r["status_ok"] for r in ok) / n if n else float("nan"),
        "energy": max((r["energy_residual"] for r in ok), default=float("nan")),
        "total": sum(r["time"] for r in ok),
    }
    for q in ("t_c", "F_max", "M_max"):
        s[f"{q}_med"] = C.med(r[f"e_{q}"] for r in ok)
        s[f"{q}_p99"] = C.pct((r[f"e_{q}"] for r in ok), 99)
    s["per_case"] = s["total"] / len(ok) if ok else float("nan")
    s["pass_dp"] = s["dp_p99"] <= TARGET_DP_P99
    s["pass_agree"] = (s["group"] >= TARGET_AGREE and s["zone"] >= TARGET_AGREE
                       and s["failed"] == 0)
    s["pass_energy"] = s["energy"] <= TARGET_ENERGY
    return s


def _borderline(ref) -> bool:
    return abs(ref["M_max"] / ref["M_Elast"] - 1.0) < BORDERLINE


def _share(flags) -> float:
    return sum(flags) / len(flags) if flags else float("nan")


def pf(b: bool) -> str:
    return "pass" if b else "**FAIL**"


def pct_s(x: float) -> str:
    return C.fmt(100 * x, ".3g") + " %" if math.isfinite(x) else "n/a"


# ----------------------------------------------------------------------------- figure
def pareto(points, floor: float = 0.0):
    """Indices of the points on the Pareto front of (time, error): a point is off the front
    when another is no slower and its error exceeds this one's by no more than ``floor``
    (the reference's own uncertainty: error differences below it are not resolved)."""
    front = []
    for i, (xi, yi) in enumerate(points):
        beaten = any((xj < xi or (xj == xi and j < i)) and yj <= yi + floor
                     for j, (xj, yj) in enumerate(points) if j != i)
        if not beaten:
            front.append(i)
    return sorted(front, key=lambda i: points[i][0])


def figure(results, path: Path, floor: float, title: str, n_sample: int) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pts, labels, fams, dflt = [], [], [], None
    for st, summ in results:
        x, y = summ["sample"]["per_case"] * 1e3, summ["sample"]["dp_p99"]
        if not (math.isfinite(x) and math.isfinite(y)):
            continue
        y = max(y, 1e-7)
        if st.is_default:
            dflt = len(pts)
        pts.append((x, y))
        labels.append(st.label)
        fams.append(st.family)
    fig, ax = plt.subplots(figsize=(8.6, 4.8), dpi=90)
    markers = {"N": ("o", "C0"), "connections": ("s", "C1"), "dt_safety": ("^", "C2"),
               "damping": ("D", "C3"), "symmetry": ("v", "C4")}
    names = {"N": "N sweep, default options", "connections": "N sweep, moment_estimate="
             "connections", "dt_safety": "dt_safety", "damping": "damping=explicit",
             "symmetry": "symmetry=full"}
    front = pareto(pts, floor if math.isfinite(floor) else 0.0)
    fx = [pts[i][0] for i in front]
    fy = [pts[i][1] for i in front]
    ax.step(fx, fy, where="post", color="0.25", lw=1.0, ls="--", zorder=1,
            label="Pareto front (error differences\nbelow the reference uncertainty\ncount as ties)")
    ax.loglog(fx, fy, "o", mfc="none", mec="0.25", ms=11, mew=0.8, zorder=1)
    seen = set()
    order = sorted(range(len(pts)), key=lambda i: pts[i])
    for rank, i in enumerate(order):
        (x, y), lab, fam = pts[i], labels[i], fams[i]
        m, c = markers[fam]
        ax.loglog(x, y, m, color=c, ms=6, zorder=3, label=None if fam in seen else names[fam])
        seen.add(fam)
        dy = (4, -10, 12, -18)[rank % 4]
        ax.annotate(lab, (x, y), textcoords="offset points", xytext=(6, dy), fontsize=6.5,
                    color=c, zorder=4)
    if dflt is not None:
        ax.loglog(*pts[dflt], "o", mfc="none", mec="red", ms=18, mew=1.8, zorder=2,
                  label="default setting")
    ax.axhline(TARGET_DP_P99, color="red", lw=0.8, ls=":", label="target: p99 <= 0.5 %")
    if math.isfinite(floor) and floor > 0:
        ax.axhspan(1e-9, floor, color="0.88", zorder=0,
                   label="below the reference's own\nuncertainty (not resolved)")
    ys = [p[1] for p in pts] + [TARGET_DP_P99]
    ax.set_ylim(min(ys) / 3, max(ys) * 3)
    ax.set_xlabel(f"time per case [ms] (warm, one process, mean over {n_sample} sample cases)")
    ax.set_ylabel("p99 relative error of dp_norm\n(non-ruptured sample cases)")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", lw=0.3, alpha=0.5)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)
    try:  # shrink to a palette PNG when Pillow is there (< 80 kB is the aim)
        from PIL import Image
        im = Image.open(path).convert("RGB").quantize(colors=64)
        im.save(path, optimize=True)
    except Exception:
        pass


# ----------------------------------------------------------------------------- main
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true",
                    help="9 settings, the 10 quick cases, 1 repeat; ..._quick outputs")
    ap.add_argument("--reference", type=Path,
                    help="reference file (default benchmarks/reference.nc; quick: "
                         "benchmarks/reference_quick.nc)")
    ap.add_argument("--repeats", type=int, help=f"calls per cheap case (default {REPEATS}; "
                                                "quick 1)")
    ap.add_argument("--figure", type=Path, help="figure path (default "
                    "docs/figures/speed_vs_error.png; quick: benchmarks/results/"
                    "speed_vs_error_quick.png)")
    args = ap.parse_args(argv)
    ref_path = args.reference or C.HERE / ("reference_quick.nc" if args.quick else
                                           "reference.nc")
    if not ref_path.exists():
        raise SystemExit(f"{ref_path} not found: run benchmarks/make_reference.py"
                         + (" --quick" if args.quick else "") + " first")
    repeats = args.repeats or (1 if args.quick else REPEATS)
    suffix = "_quick" if args.quick else ""
    fig_path = args.figure or (C.RESULTS / f"speed_vs_error{suffix}.png" if args.quick
                               else C.ROOT / "docs" / "figures" / "speed_vs_error.png")

    refs, rattrs = load_reference(ref_path)
    sample = [r for r in refs if r["bc"].kind == "sample"]
    fixed = [r for r in refs if r["bc"].kind != "sample"]
    from kernel import warm_up
    digest0 = C.kernel_digest()
    head = C.machine_block("Speed against error of the numerical settings")
    t_compile = warm_up()
    st_list = settings(args.quick)
    floor = C.pct((r["dp_unc"] for r in sample if r["status"] != "ruptured"), 99)
    lines = [head,
             f"- reference: {ref_path.name}, N = {rattrs.get('reference_N')}, dt_safety "
             f"{rattrs.get('dt_safety')}, git {rattrs.get('git_commit')}, made "
             f"{rattrs.get('date')}; kernel source digest of the reference "
             f"{rattrs.get('kernel_source_digest')}"
             + ("" if rattrs.get("kernel_source_digest") == digest0 else
                " (**differs from this kernel's: the reference may be stale**)"),
             f"- cases: {len(sample)} of the grid sample ({sum(r['status'] == 'ruptured' for r in sample)} "
             f"ruptured in the reference), {len(fixed)} reference + hard cases; "
             f"{len(st_list)} settings; base options ModelParams(max_R_D=7)",
             f"- timing: settings interleaved case by case; warm (kernel loaded in {t_compile:.2f} s before), one process, "
             f"perf_counter around each simulate() call, median of {repeats} calls for calls "
             "under 1 s; time per case = total over the sample / cases",
             f"- reference uncertainty (N={rattrs.get('levels_N', ['?', '?'])[-2]} vs "
             f"N={rattrs.get('reference_N')}): p99 of the dp_norm relative difference over "
             f"the non-ruptured sample cases {floor:.1e}; errors below it are not resolved",
             ""]
    print("\n".join(lines), flush=True)

    results, all_rows = [], []
    t0 = time.perf_counter()
    for st, rows in zip(st_list, measure_all(st_list, refs, repeats)):
        srows = [r for r in rows if r["ref"]["bc"].kind == "sample"]
        frows = [r for r in rows if r["ref"]["bc"].kind != "sample"]
        summ = {"sample": summarize(srows), "fixed": summarize(frows)}
        results.append((st, summ))
        all_rows.append((st, rows))
        print(f"  measured {st.label:24s} {summ['sample']['per_case'] * 1e3:8.2f} ms/case, "
              f"p99 dp_norm {summ['sample']['dp_p99']:.2e}", file=sys.stderr, flush=True)
    elapsed = time.perf_counter() - t0

    dflt = next((s for st, s in results if st.is_default), None)
    t_def = dflt["sample"]["per_case"] if dflt else float("nan")
    e_def = dflt["sample"]["dp_p99"] if dflt else float("nan")

    out = []
    out.append("## Grid sample: speed and error per setting")
    out.append("")
    out.append("Errors are relative to the reference; p99 over the non-ruptured (ruptured) "
               f"sample cases; with {len(sample)} cases p99 is close to the largest error.  "
               "'x default' ratios are measured in this run.  'not borderline': "
               f"without the {sum(_borderline(r) for r in sample)} sample case(s) whose "
               f"reference M_max is within {100 * BORDERLINE:g} % of M_Elast (information "
               "only; the target uses every case).")
    out.append("")
    head1 = ["setting", "ms/case", "x default", "total s", "dp med", "dp p99",
             "dp p99 ruptured", "dp p99 / default", "t_c p99", "F_max p99", "M_max p99",
             "group agree", "zone agree", "zone agree, not borderline", "max energy resid",
             "dp p99 <= 0.5 %", "group & zone >= 99 %", "energy <= 1e-4"]
    rows1 = []
    for st, summ in results:
        s = summ["sample"]
        rows1.append([("**" + st.label + "**") if st.is_default else st.label,
                      C.fmt(s["per_case"] * 1e3, ".3g"), C.fmt(s["per_case"] / t_def, ".2f"),
                      C.fmt(s["total"], ".3g"), C.fmt(s["dp_med"], ".1e"),
                      C.fmt(s["dp_p99"], ".1e"), C.fmt(s["dp_p99_rupt"], ".1e"),
                      C.fmt(s["dp_p99"] / e_def if e_def else float("nan"), ".2g"),
                      C.fmt(s["t_c_p99"], ".1e"), C.fmt(s["F_max_p99"], ".1e"),
                      C.fmt(s["M_max_p99"], ".1e"), pct_s(s["group"]), pct_s(s["zone"]),
                      pct_s(s["zone_nb"]),
                      C.fmt(s["energy"], ".1e"), pf(s["pass_dp"]), pf(s["pass_agree"])
                      + (f" ({s['failed']} failed)" if s["failed"] else ""),
                      pf(s["pass_energy"])])
    out.append(C.md_table(head1, rows1))
    out.append("")
    out.append("## Reference and hard cases: worst error per setting")
    out.append("")
    out.append("The same settings on the " + ", ".join(r["bc"].name for r in fixed)
               + " cases (deliberately extreme; not part of the targets).")
    out.append("")
    head2 = ["setting", "ms/case", "dp max (non-ruptured)", "dp max (ruptured)",
             "t_c max", "F_max max", "group agree", "zone agree", "max energy resid"]
    rows2 = []
    for (st, summ), (_, rows) in zip(results, all_rows):
        fr = [r for r in rows if r["ref"]["bc"].kind != "sample" and not r["failed"]]
        nonr = [r["e_dp_norm"] for r in fr if r["ref"]["status"] != "ruptured"]
        rup = [r["e_dp_norm"] for r in fr if r["ref"]["status"] == "ruptured"]
        s = summ["fixed"]
        rows2.append([st.label, C.fmt(s["per_case"] * 1e3, ".3g"),
                      C.fmt(max(nonr, default=float("nan")), ".1e"),
                      C.fmt(max(rup, default=float("nan")), ".1e"),
                      C.fmt(max((r["e_t_c"] for r in fr), default=float("nan")), ".1e"),
                      C.fmt(max((r["e_F_max"] for r in fr), default=float("nan")), ".1e"),
                      f"{sum(r['group_ok'] for r in fr)}/{s['n']}",
                      f"{sum(r['zone_ok'] for r in fr)}/{s['n']}", C.fmt(s["energy"], ".1e")])
    out.append(C.md_table(head2, rows2))
    out.append("")
    out.append("## Disagreements with the reference (group, zone, status)")
    out.append("")
    drows = []
    for st, rows in all_rows:
        for r in rows:
            ref = r["ref"]
            if r["failed"]:
                drows.append([st.label, ref["bc"].name, "failed", r["failed"], "", ""])
                continue
            if r["group_ok"] and r["zone_ok"] and r["status_ok"]:
                continue
            margin = ref["M_max"] / ref["M_Elast"] - 1.0
            drows.append([st.label, ref["bc"].name,
                          f"{ref['status']}/{ref['group'] or '-'}/{ref['zone']}",
                          f"{r['status']}/{r['group'] or '-'}/{r['zone']}",
                          f"{margin:+.2e}", C.fmt(r["e_dp_norm"], ".1e")])
    if drows:
        out.append("Reference vs setting as status/group/zone; the M_max/M_Elast - 1 margin "
                   "of the reference tells a borderline zone (a margin below the M_max error "
                   "cannot be resolved).")
        out.append("")
        out.append(C.md_table(["setting", "case", "reference", "setting's", "ref M_max/M_Elast - 1",
                               "dp rel err"], drows))
    else:
        out.append("None: every setting reproduces every case's status, group and zone.")
    out.append("")
    passing = [(st, s["sample"]) for st, s in results
               if s["sample"]["pass_dp"] and s["sample"]["pass_agree"]
               and s["sample"]["pass_energy"]]
    if passing:
        st, s = min(passing, key=lambda x: x[1]["per_case"])
        out.append(f"Fastest setting meeting all three targets on the sample: **{st.label}**, "
                   f"{s['per_case'] * 1e3:.3g} ms/case ({s['per_case'] / t_def:.2f} x the "
                   f"default), p99 dp_norm error {s['dp_p99']:.1e}.")
    else:
        out.append("No setting meets all three targets on the sample.")
    out.append("")
    out.append(f"Measured in {elapsed:.0f} s.  Figure: {fig_path}.")
    warn = C.digest_warning(digest0)
    if warn:
        out += ["", warn]
    text = "\n".join(out)
    print(text, flush=True)

    C.RESULTS.mkdir(parents=True, exist_ok=True)
    (C.RESULTS / f"speed_vs_error{suffix}.md").write_text("\n".join(lines) + "\n" + text + "\n")
    with open(C.RESULTS / f"speed_vs_error{suffix}_cases.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["setting", "case", "kind", "time_s", "loop_s", "runs", "status", "group",
                    "zone", "ref_status", "ref_group", "ref_zone", "dp_norm", "ref_dp_norm",
                    "e_dp_norm", "e_t_c", "e_F_max", "e_M_max", "energy_residual", "steps",
                    "failed"])
        for st, rows in all_rows:
            for r in rows:
                ref = r["ref"]
                g = r.get
                w.writerow([st.label, ref["bc"].name, ref["bc"].kind, g("time"), g("loop"),
                            g("runs"), g("status"), g("group"), g("zone"), ref["status"],
                            ref["group"], ref["zone"], g("dp_norm"), ref["dp_norm"],
                            g("e_dp_norm"), g("e_t_c"), g("e_F_max"), g("e_M_max"),
                            g("energy_residual"), g("steps"), r["failed"]])
    figure(results, fig_path, floor,
           f"stemsweep speed vs error ({C.cpu_model()}; {'QUICK, ' if args.quick else ''}"
           f"{len(sample)} sample cases)", len(sample))
    print(f"(figure {fig_path}: {fig_path.stat().st_size / 1024:.0f} kB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
