"""Helpers shared by the benchmark scripts: machine description, timing, errors, tables.

Not a benchmark itself.  Every script prints ``machine_block()`` first, so each table
says where and when it was measured.
"""
from __future__ import annotations

import datetime as _dt
import math
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable, Iterable, Sequence

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results"


# ----------------------------------------------------------------------------- machine
def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def core_counts() -> tuple[int, int, int]:
    """(logical CPUs, physical cores, CPUs this process may run on)."""
    logical = os.cpu_count() or 0
    phys = set()
    try:
        pid = core = None
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("physical id"):
                pid = line.split(":")[1].strip()
            elif line.startswith("core id"):
                core = line.split(":")[1].strip()
            elif not line.strip() and core is not None:
                phys.add((pid, core))
                pid = core = None
        if core is not None:
            phys.add((pid, core))
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        usable = logical
    return logical, len(phys) or logical, usable


def git_commit() -> str:
    try:
        from sweep.version import code_version
        return code_version()[1] or "unknown"
    except Exception:  # the benchmark must not die for a missing git
        return "unknown"


def kernel_digest() -> str:
    """Digest of the kernel's sources as they are on disk now (the numba cache key)."""
    try:
        from kernel.jit import source_digest
        return source_digest()
    except Exception:
        return "unknown"


def digest_warning(start: str) -> str:
    """A loud line when the kernel's sources changed since ``start`` (someone edited the
    tree during the measurement: later runs measured other code, or compiled it)."""
    now = kernel_digest()
    if now == start:
        return ""
    return (f"**WARNING: the kernel sources changed during this run (digest {start} -> {now}): "
            "code loaded after the change (subprocesses, worker processes) is not the code "
            "loaded before it, and may have been compiled during a timed run; rerun on a "
            "tree nobody edits.**")


def publish(head: str, out: list[str], digest0: str, name: str) -> str:
    """Print a report (with the kernel-changed warning if its sources changed since
    ``digest0``) and write it, after ``head``, to results/NAME.md; returns its text."""
    warn = digest_warning(digest0)
    if warn:
        out = out + ["", warn]
    text = "\n".join(out)
    print(text, flush=True)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / f"{name}.md").write_text(head + "\n\n" + text + "\n")
    return text


def versions() -> dict[str, str]:
    import numba
    out = {"python": platform.python_version(), "numba": numba.__version__,
           "numpy": np.__version__}
    try:
        import llvmlite
        out["llvmlite"] = llvmlite.__version__
    except ImportError:
        pass
    return out


def now_iso() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def machine_block(title: str, command: str | None = None) -> str:
    """Markdown header: what, when, where (CPU, cores, load), which code and versions."""
    logical, phys, usable = core_counts()
    v = versions()
    try:
        load = "%.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        load = "n/a"
    cmd = command or "python " + " ".join([Path(sys.argv[0]).as_posix()] + sys.argv[1:])
    lines = [
        f"# {title}",
        "",
        f"- command: `{cmd}`",
        f"- date: {now_iso()}",
        f"- machine: {cpu_model()}; {logical} logical CPUs, {phys} physical cores, "
        f"{usable} usable by this process; {platform.system()} {platform.release()}",
        f"- load average at start (1, 5, 15 min): {load}"
        + ("  (**the machine was busy: timings are noisy**)" if _busy() else ""),
        "- " + ", ".join(f"{k} {val}" for k, val in v.items()),
        f"- code: git {git_commit()}, kernel sources digest {kernel_digest()}",
    ]
    return "\n".join(lines)


def _busy() -> bool:
    try:
        return os.getloadavg()[0] > 0.5
    except OSError:
        return False


# ----------------------------------------------------------------------------- timing
def timed_median(fn: Callable[[], object], repeats: int, cheap_below: float = 1.0
                 ) -> tuple[float, object, int]:
    """Run ``fn`` once; if it took less than ``cheap_below`` s run it up to ``repeats``
    times in all.  Returns (median seconds, last return value, runs)."""
    times = []
    t = time.perf_counter()
    out = fn()
    times.append(time.perf_counter() - t)
    if times[0] < cheap_below:
        for _ in range(repeats - 1):
            t = time.perf_counter()
            out = fn()
            times.append(time.perf_counter() - t)
    return float(np.median(times)), out, len(times)


# ----------------------------------------------------------------------------- errors
def rel_err(x: float, ref: float) -> float:
    """|x - ref| / |ref| (NaN when either is not finite or ref is 0)."""
    if not (math.isfinite(x) and math.isfinite(ref)) or ref == 0:
        return float("nan")
    return abs(x - ref) / abs(ref)


def pct(values: Iterable[float], q: float) -> float:
    a = np.asarray([v for v in values if math.isfinite(v)], dtype=float)
    return float(np.percentile(a, q)) if a.size else float("nan")


def med(values: Iterable[float]) -> float:
    return pct(values, 50.0)


# ----------------------------------------------------------------------------- output
def fmt(x, spec: str = ".3g") -> str:
    if x is None:
        return "-"
    if isinstance(x, str):
        return x
    if isinstance(x, (float, np.floating)) and not math.isfinite(x):
        return "n/a"
    return format(x, spec)


def md_table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for r in rows:
        out.append("| " + " | ".join(str(c) for c in r) + " |")
    return "\n".join(out)


def env_without_cache_override() -> dict[str, str]:
    env = dict(os.environ)
    env.pop("STEMSWEEP_CACHE_DIR", None)
    return env


def run_quiet(cmd: list[str], env: dict[str, str] | None = None, timeout: float = 1800
              ) -> tuple[float, subprocess.CompletedProcess]:
    """Run a command; (wall seconds seen from outside, completed process).  Raises with
    its stderr when it fails."""
    t = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=timeout)
    wall = time.perf_counter() - t
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")
    return wall, p
