"""Session fixtures shared by the tests of every component.

Each cube or reference run here is computed once per session, by the real sweep, the
first time a test asks for it; tests that write next to a reference get a directory of
their own holding a copy.  The helper modules (``sweep_helpers``, ``analysis_support``,
``chain_reference``, ``cf_check``, ``chromium_cdp``) live in ``tests/helpers/``, on the
import path through ``pythonpath`` in ``pyproject.toml``.
"""
from __future__ import annotations

import shutil
from types import SimpleNamespace

import pytest


@pytest.fixture(scope="session")
def chain_reference():
    """Independent assembly of the docs/model.md chain (helpers/chain_reference.py)."""
    import chain_reference as _chain
    return SimpleNamespace(symmetric_frequencies=_chain.symmetric_frequencies,
                           scheme_frequencies=_chain.scheme_frequencies,
                           omega_max=_chain.omega_max)


@pytest.fixture(scope="session")
def main_cube():
    """(path, dataset) of analysis_support's ``main`` cube (4 v_in x 3 D_b x 12 D_t)."""
    import analysis_support
    path = analysis_support.cube("main")
    return path, analysis_support.load(path)


@pytest.fixture(scope="session")
def _small_reference(tmp_path_factory):
    import sweep_helpers
    return sweep_helpers.reference(tmp_path_factory.mktemp("small-ref"),
                                   sweep_helpers.SMALL_GRID)


@pytest.fixture(scope="module")
def small_ref(_small_reference, tmp_path_factory):
    """A directory of this module's own with ``grid.toml`` (SMALL_GRID) and ``ref.nc``,
    the cube of that grid run uninterrupted on 2 ranks (computed once a session)."""
    d = tmp_path_factory.mktemp("ref")
    for name in ("grid.toml", "ref.nc"):
        shutil.copy(_small_reference / name, d / name)
    return d


@pytest.fixture(scope="module")
def main(main_cube, request):
    """The main cube as (path, dataset), and, for a test module that names its analysis
    module in ``ANALYSIS`` (damage, momentum, ...), that module's ``--json`` answer on it."""
    module = getattr(request.module, "ANALYSIS", None)
    if module is None:
        return main_cube
    from analysis_support import run_json
    return (*main_cube, run_json(module, [main_cube[0]]))
