"""Code version and git commit, for the cube's attributes."""
from __future__ import annotations

import subprocess
import threading
from importlib import metadata
from pathlib import Path
from typing import Optional


def code_version() -> tuple[str, Optional[str]]:
    """(package version, git commit with '-dirty' if the tree has changes, or None)."""
    try:
        version = metadata.version("stemsweep")
    except metadata.PackageNotFoundError:
        version = "unknown"
    root = Path(__file__).resolve().parent.parent
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"],
                                capture_output=True, text=True, timeout=5)
        if commit.returncode != 0:
            return version, None
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain",
                                "--untracked-files=no"], capture_output=True, text=True,
                               timeout=5)
        suffix = "-dirty" if dirty.stdout.strip() else ""
        return version, commit.stdout.strip() + suffix
    except (OSError, subprocess.SubprocessError):
        return version, None


class PendingVersion:
    """``code_version()`` computed in a thread from now on: its two git calls take about
    50 ms, which rank 0 would otherwise spend at the end of every run, after the cases."""

    def __init__(self) -> None:
        self._out: Optional[tuple[str, Optional[str]]] = None
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        self._out = code_version()

    def result(self) -> tuple[str, Optional[str]]:
        self._thread.join()
        return self._out if self._out is not None else ("unknown", None)
