"""The ensemble at scale: the default grid x S samples (default 64: 88,704 cases) on 1 and 2
ranks, with the default error control; cases/s, peak resident memory of each rank, the
cube's size on disk, the time to assemble and write it; and a job-array merge.

    python benchmarks/ensemble_scale.py                     # S = 64, ranks 2 then 1
    python benchmarks/ensemble_scale.py --samples 8 --ranks 2 --merge-samples 8   # a check

Each run is ``mpiexec -n R python -m sweep run --ensemble wood --samples S --seed 1`` with
every rank under ``/usr/bin/time`` (peak RSS of that process, kB); cases/s and the cube's
assembly time are the sweep's own summary lines.  The merge: the same ensemble (of
``--merge-samples`` samples) as a 2-part job array (``--part K/2``, each part on 1 rank, one
after the other) and ``sweep merge`` of the two part cubes, under ``/usr/bin/time``.
One run per row (each takes minutes): the machine's load is in the header.
"""
from __future__ import annotations

import argparse
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as C  # noqa: E402
from error_control_cost import _mpiexec  # noqa: E402

RATE = re.compile(r"cases ([\d.]+) s\), ([\d.]+) cases/s on (\d+) rank\(s\); cube assembled "
                  r"and written in ([\d.]+) s")
RSS = re.compile(r"^rank (\d+) peak RSS (\d+) kB$", re.M)
TIME = shutil.which("time") or "/usr/bin/time"


def _ranked(cmd: list[str]) -> list[str]:
    """``cmd`` under /usr/bin/time, labelled with the MPI rank (MPICH's PMI_RANK)."""
    quoted = " ".join(f"'{c}'" for c in cmd)
    return ["sh", "-c", f'exec {TIME} -f "rank ${{PMI_RANK:-0}} peak RSS %M kB" {quoted}']


def sweep(ranks: int, samples: int, out: Path, extra: list[str] = ()) -> dict:
    cmd = [_mpiexec(), "-n", str(ranks)] + _ranked(
        [sys.executable, "-m", "sweep", "run", "--ensemble", "wood", "--samples", str(samples),
         "--seed", "1", "--out", str(out), "--force", "--quiet", *extra])
    wall, p = C.run_quiet(cmd, env=C.env_without_cache_override(), timeout=4 * 3600)
    m = RATE.search(p.stdout)
    if not m:
        raise SystemExit(f"no timing line in the sweep's output:\n{p.stdout}")
    rss = {int(r): int(kb) / 1024 for r, kb in RSS.findall(p.stderr)}
    return {"wall": wall, "cases_s": float(m.group(1)), "rate": float(m.group(2)),
            "write": float(m.group(4)), "rss": rss, "size": out.stat().st_size / 2 ** 20,
            "summary": p.stdout}


def reads(path: Path, repeats: int = 5) -> list[list[str]]:
    """Median seconds to open the cube and read every variable of one sample, of one cell
    over all samples, and dp_norm of one cell over all samples (xarray, as a user would)."""
    import xarray as xr

    def one(select) -> float:
        t = time.perf_counter()
        with xr.open_dataset(path) as ds:
            select(ds).load()
        return time.perf_counter() - t

    picks = [("every variable of one sample", lambda ds: ds.isel(sample=ds.sizes["sample"] // 2)),
             ("every variable of one cell, all samples",
              lambda ds: ds.isel(v_in=4, D_b=7, D_t=5)),
             ("dp_norm of one cell, all samples",
              lambda ds: ds["dp_norm"].isel(v_in=4, D_b=7, D_t=5))]
    return [[name, f"{C.med(one(fn) for _ in range(repeats)):.3f}"] for name, fn in picks]


def merge(samples: int, tmp: Path) -> dict:
    parts = []
    for k in range(2):
        out = tmp / f"part{k}.nc"
        sweep(1, samples, out, ["--part", f"{k}/2"])
        parts.append(str(out))
    merged = tmp / "merged.nc"
    t = time.perf_counter()
    _, p = C.run_quiet(_ranked([sys.executable, "-m", "sweep", "merge", *parts, "--out",
                                str(merged), "--force"]))
    wall = time.perf_counter() - t
    rss = int(RSS.search(p.stderr).group(2)) / 1024
    return {"wall": wall, "rss": rss, "size": merged.stat().st_size / 2 ** 20,
            "parts": sum(Path(x).stat().st_size for x in parts) / 2 ** 20}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=64)
    ap.add_argument("--ranks", type=int, nargs="+", default=[2, 1])
    ap.add_argument("--merge-samples", type=int, default=16,
                    help="samples of the job-array merge measurement (0: skip)")
    ap.add_argument("--keep", metavar="DIR", help="keep the cubes in DIR")
    args = ap.parse_args(argv)
    digest0 = C.kernel_digest()
    head = C.machine_block(f"Ensemble at scale: the default grid x {args.samples} samples")
    print(head, flush=True)
    tmp = Path(args.keep or tempfile.mkdtemp(prefix="ens-scale-"))
    tmp.mkdir(parents=True, exist_ok=True)
    rows, summaries = [], []
    for ranks in args.ranks:
        r = sweep(ranks, args.samples, tmp / f"ens{args.samples}_r{ranks}.nc")
        cases = 1386 * args.samples
        rows.append([ranks, cases, f"{r['wall']:.1f}", f"{r['cases_s']:.1f}", f"{r['rate']:.1f}",
                     ", ".join(f"{r['rss'][k]:.0f}" for k in sorted(r["rss"])),
                     f"{r['size']:.1f}", f"{r['write']:.2f}"])
        summaries.append(f"{ranks} rank(s):\n```\n{r['summary'].strip()}\n```")
        print(rows[-1], flush=True)
    out = [C.md_table(["ranks", "cases", "wall s", "case phase s", "cases/s",
                       "peak RSS per rank MB (rank 0, 1, ...)", "cube MB", "cube write s"],
                      rows), ""]
    out += [C.md_table(["read (open + load, median of 5)", "s"],
                       reads(tmp / f"ens{args.samples}_r{args.ranks[0]}.nc")), ""]
    if args.merge_samples:
        m = merge(args.merge_samples, tmp)
        out += [f"Job array of the default grid x {args.merge_samples} samples in 2 parts "
                f"(sample ranges): `sweep merge` of the part cubes ({m['parts']:.1f} MB) into "
                f"one cube ({m['size']:.1f} MB): {m['wall']:.2f} s wall, peak RSS "
                f"{m['rss']:.0f} MB.", ""]
    out += summaries
    C.publish(head, out, digest0, f"ensemble_scale_S{args.samples}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
