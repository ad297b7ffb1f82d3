"""The one numba decorator of the kernel, with a cache that cannot go stale.

Numba keys its on-disk cache on the source of the file that defines the *called* function
only: a change in ``bending.py`` would leave a cached ``integrate`` using the old bending
law.  So every kernel function is cached in a directory named after a digest of all the
kernel's sources (and the numba version): any edit lands in a fresh directory.

Where: ``$STEMSWEEP_CACHE_DIR`` if set, else ``$NUMBA_CACHE_DIR/stemsweep``, else
``$XDG_CACHE_HOME/stemsweep`` (``~/.cache/stemsweep``).  Writes are atomic (numba writes a
temporary file and renames it), so ranks sharing the directory cannot corrupt it; the sweep
still compiles on rank 0 first so that the other ranks load instead of compiling again.
"""
from __future__ import annotations

import contextlib
import hashlib
import os
import sys
from pathlib import Path


class _Refuse:
    """An import hook that refuses the named modules (and their submodules): numba catches
    the ImportError and goes on without them.  A refused import leaves nothing behind in
    ``sys.modules``, so the module imports normally once the hook is removed."""

    def __init__(self, names, why):
        self.names, self.why = tuple(names), why

    def find_spec(self, name, path=None, target=None):
        if any(name == n or name.startswith(n + ".") for n in self.names):
            raise ImportError(f"{name}: {self.why}")
        return None


@contextlib.contextmanager
def _refusing(names, why):
    names = [n for n in names if n not in sys.modules]
    if not names:
        yield
        return
    hook = _Refuse(names, why)
    sys.meta_path.insert(0, hook)
    try:
        yield
    finally:
        sys.meta_path.remove(hook)


# ``import numba`` imports scipy only to check that its version is >= 1.0, and yaml only to
# read a ``.numba_config.yaml`` in the working directory: 40 ms of every process's start-up
# (benchmarks/startup_cost.py).  Neither is wanted here: scipy (imported by the ensembles
# for sampling) is >= 1.0 by the project's own requirement, and yaml is refused only where
# there is no such file (with one, numba reads it as usual).
with _refusing(["scipy"] + ([] if os.path.isfile(".numba_config.yaml") else ["yaml"]),
               "not imported while numba loads"):
    import numba
from numba import njit  # noqa: E402
from numba.core import config as _numba_config  # noqa: E402

_KERNEL_DIR = Path(__file__).resolve().parent


def source_digest() -> str:
    """Digest of every kernel source file and the numba version (16 hex digits)."""
    h = hashlib.sha256(numba.__version__.encode())
    for path in sorted(_KERNEL_DIR.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> Path:
    """Directory holding this kernel version's compiled code."""
    base = os.environ.get("STEMSWEEP_CACHE_DIR")
    if base:
        root = Path(base)
    elif os.environ.get("NUMBA_CACHE_DIR"):
        root = Path(os.environ["NUMBA_CACHE_DIR"]) / "stemsweep"
    else:
        xdg = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
        root = Path(xdg) / "stemsweep"
    return root / f"kernel-{source_digest()}"


_CACHE_DIR = str(cache_dir())


def cache_is_filled() -> bool:
    """Whether this kernel version's compiled loop (``integrate.integrate_from``, its one
    entry point) is in the cache already (then every process only loads it, and several
    may do so at once)."""
    return any(Path(_CACHE_DIR).glob("*/integrate.integrate_from-*.nbi"))


def kernel_njit(fn):
    """``@njit(cache=True, nogil=True)`` with the digest-keyed cache directory.

    numba picks the cache location when the function is decorated, from
    ``numba.config.CACHE_DIR``; it is set for the decoration only, so other numba code in
    the process keeps its own cache location.
    """
    saved = _numba_config.CACHE_DIR
    _numba_config.CACHE_DIR = _CACHE_DIR
    try:
        # error_model="numpy": a division by zero gives inf/nan, caught by the finiteness
        # check, instead of a Python exception raised from inside the loop.
        return njit(cache=True, nogil=True, error_model="numpy")(fn)
    finally:
        _numba_config.CACHE_DIR = saved


def phase_njit(fn):
    """``kernel_njit`` for the phases of the time loop (integrate.py): inlined into the
    loop by numba itself (``inline="always"``).  Left to LLVM they stay calls, and a call
    that passes a namedtuple of arrays passes every array's fields one by one: the loop
    ran 2-3x slower (benchmarks/kernel_compare.py).  Inlined, the loop is one function,
    compiled as the unsplit loop was."""
    saved = _numba_config.CACHE_DIR
    _numba_config.CACHE_DIR = _CACHE_DIR
    try:
        return njit(cache=True, nogil=True, error_model="numpy", inline="always")(fn)
    finally:
        _numba_config.CACHE_DIR = saved


def loop_njit(fn):
    """``kernel_njit`` for the stepping loop itself (integrate.py), compiled without numba's
    reference counting (``_nrt=False``).  The loop allocates nothing: its arrays come from
    its caller, which owns them for the whole run, so counting references to them is pure
    cost, and numba cannot drop the counts it makes for the arrays handed to the inlined
    phases where they cross a branch: an atomic increment and decrement per array and
    phase, as much time as the step's arithmetic."""
    saved = _numba_config.CACHE_DIR
    _numba_config.CACHE_DIR = _CACHE_DIR
    try:
        return njit(cache=True, nogil=True, error_model="numpy", _nrt=False)(fn)
    finally:
        _numba_config.CACHE_DIR = saved


@contextlib.contextmanager
def without_blas_probe():
    """Load or compile the kernel without numba's BLAS probe.

    On its first compile or cache load in a process numba imports ``numba.np.arraymath``,
    which probes for BLAS by importing ``scipy.linalg`` whenever scipy is installed (it is:
    the ensembles sample with scipy.stats): 0.21 s of the 0.25-0.30 s a rank took to load
    the cached loop, against 0.14 s without scipy installed.  The kernel calls no BLAS
    (np.dot, np.linalg), so the probe is made to fail for the load only: numba then leaves
    out its BLAS-backed functions, which the kernel does not use (if it ever did, compiling
    it would fail loudly).  A process that imported scipy.linalg before is left alone, and
    scipy.linalg imports normally afterwards (a failed import is not cached)."""
    with _refusing(["scipy.linalg"], "not imported while the kernel loads"):
        yield


@contextlib.contextmanager
def loading_without_registries(dispatcher):
    """Load ``dispatcher``'s cached machine code without numba's registry set-up.

    Before it loads a cached function numba 'refreshes' its target context: it imports
    some 60 modules of implementations (numba.cpython.*, numba.np.*, typed containers,
    jitclass ...) and installs their registries, which only a *compile* needs: 80-100 ms
    of the 140-175 ms a process took to load the loop.  Loading needs only numba's
    runtime (NRT: the kernel allocates its work arrays).  So the first refresh of the
    context inside this block initializes the runtime alone, and removes itself: any later
    refresh, such as a compile after a cache miss, is numba's own and loads everything.
    The loaded code is the same machine code either way (the test suite compares results
    with a process that loaded it the plain way)."""
    ctx = dispatcher.targetctx

    def runtime_only():
        del ctx.refresh          # once; then the class's refresh again
        from numba.core.runtime import nrt
        nrt.rtsys.initialize(ctx)

    ctx.refresh = runtime_only
    try:
        yield
    finally:
        ctx.__dict__.pop("refresh", None)
