"""Every case of a default-grid cube against one run at twice its segments.

    python benchmarks/grid_vs_finer.py CUBE [--procs 2]

No converged reference exists on the grid; a run at N' = 2(N - 1) + 1 of each case's
reported N (error control off, the cube's options otherwise: the defaults) shows, where the
levels converge at second order, about 3/4 of the reported dp_norm's error, and more where
the finer run is itself off.  Prints intact p99 and max of |d(N) - d(N')| / d(N'), the
same for first-contact ruptures (absolute), the share of cases within their own
``dp_norm_error`` and the worst ratio, and outcome agreement (status, group, zone).
"""
from __future__ import annotations

import argparse
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np  # noqa: E402

import _common as C  # noqa: E402


def _finer(task):
    from kernel import Case, ModelParams
    from kernel.run import simulate_once
    D_b, D_t, v_in, N = task
    r = simulate_once(Case(D_b, D_t, v_in), ModelParams(N=2 * (N - 1) + 1, dp_tolerance=0.0))
    return r.status, r.group or "", int(r.zone), r.dp_norm


def _init():
    from kernel import warm_up
    warm_up()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("cube")
    ap.add_argument("--procs", type=int, default=2)
    args = ap.parse_args(argv)
    import xarray as xr
    digest0 = C.kernel_digest()
    head = C.machine_block("The default grid against runs at twice the segments")
    with xr.open_dataset(args.cube) as ds:
        st = ds.stack(c=("v_in", "D_b", "D_t")).load()
    flags = dict(zip(st["status"].attrs["flag_meanings"].split(),
                     st["status"].attrs["flag_values"]))
    gflags = dict(zip(st["group"].attrs["flag_values"], st["group"].attrs["flag_meanings"].split()))
    keep = np.isin(st["status"].values, [flags["ok"], flags["ruptured"]])
    sel = st.isel(c=np.flatnonzero(keep))
    tasks = [(float(a), float(b), float(v), int(n)) for a, b, v, n in
             zip(sel["D_b"].values, sel["D_t"].values, sel["v_in"].values, sel["N"].values)]
    with ProcessPoolExecutor(max_workers=args.procs, initializer=_init) as ex:
        fine = list(ex.map(_finer, tasks, chunksize=8))
    dp = sel["dp_norm"].values
    est = sel["dp_norm_error"].values
    status = sel["status"].values
    ok = status == flags["ok"]
    first = (status == flags["ruptured"]) & (sel["rupture_contact"].values == 1)
    d_f = np.array([f[3] for f in fine])
    diff = np.abs(dp - d_f)
    rel = diff / np.abs(d_f)
    names = {v: k for k, v in flags.items()}
    gname = [gflags.get(int(g), "") for g in sel["group"].values]
    agree = sum((names[int(s)], ("" if gn == "none" else gn), int(z)) == f[:3]
                for s, gn, z, f in zip(status, gname, sel["zone"].values, fine))
    within = diff <= est
    rows = [("intact, relative", f"{np.percentile(rel[ok], 99) * 100:.3f} %",
             f"{rel[ok].max() * 100:.3f} %", int((rel[ok] > 1e-3).sum()), int(ok.sum())),
            ("first-contact ruptures, absolute", f"{np.percentile(diff[first], 99):.2e}",
             f"{diff[first].max():.2e}", int((diff[first] > 2e-3).sum()), int(first.sum()))]
    out = ["", C.md_table(("cases", "p99", "max", "above the target", "of"), rows), "",
           f"Within their own dp_norm_error: {within.mean() * 100:.1f} % of {len(tasks)}; "
           f"worst |difference| / estimate {np.max(diff / est):.2f}.  Status, group and zone "
           f"the same as the finer run's: {agree}/{len(tasks)}."]
    print(head)
    C.publish(head, out, digest0, "grid_vs_finer")
    return 0


if __name__ == "__main__":
    sys.exit(main())
