"""kernel.cache_is_filled: what the sweep reads to let every rank load the cache at once."""
import os
import subprocess
import sys

import pytest

PROBE = ("from kernel import cache_is_filled, warm_up; before = cache_is_filled(); "
         "warm_up(); print(before, cache_is_filled())")


@pytest.mark.slow
def test_empty_then_filled(tmp_path):
    """An empty cache directory reads as empty (rank 0 then compiles alone first), and the
    cache that warm_up() writes reads as filled (then all ranks load it at once)."""
    env = dict(os.environ, STEMSWEEP_CACHE_DIR=str(tmp_path))
    env.pop("NUMBA_CACHE_DIR", None)
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True,
                         text=True, check=True).stdout.split()
    assert out == ["False", "True"]


LOAD = ("import sys; from kernel import warm_up, simulate, Case, ModelParams; warm_up(); "
        "print('scipy.linalg' in sys.modules); import scipy.linalg, scipy.stats; "
        "print(scipy.stats.norm.ppf(0.975) > 1.95); "
        "print(repr(simulate(Case(0.6, 0.6, 5.0), ModelParams(dp_tolerance=0.0)).dp_norm))")
PLAIN = ("from kernel import simulate, Case, ModelParams; "
         "print(repr(simulate(Case(0.6, 0.6, 5.0), ModelParams(dp_tolerance=0.0)).dp_norm))")


def test_loading_the_kernel_skips_numbas_blas_probe():
    """warm_up() loads the kernel without numba importing scipy.linalg (0.2 s a process),
    scipy.linalg and scipy.stats import normally afterwards, and the kernel's results are
    those of a process that loaded it the plain way (numba's BLAS probe on)."""
    out = subprocess.run([sys.executable, "-c", LOAD], capture_output=True, text=True,
                         check=True).stdout.split()
    plain = subprocess.run([sys.executable, "-c", PLAIN], capture_output=True, text=True,
                           check=True).stdout.split()
    assert out[:2] == ["False", "True"]
    assert out[2] == plain[0]
