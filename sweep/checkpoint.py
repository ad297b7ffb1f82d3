"""Checkpoint of finished records, so an interrupted sweep loses at most a few seconds.

Layout: ``<out>.parts/manifest.json`` (what run the records belong to: the grid and
options digests, the record layout) and immutable part files
``part-<run>-r<rank>-<seq>.npy``, each a structured array of records.  Every rank writes its
own files, so there is no rank-0 bottleneck; a file is written under a temporary name and
renamed into place, so a killed rank leaves either a whole file or none.  Resuming reads
every part file; a case found twice (a rank killed between writing and reporting) has the
same physics both times, and the first copy is kept.
"""
from __future__ import annotations

import io
import json
import os
import shutil
import time
from pathlib import Path
from typing import Optional

import numpy as np

from kernel import ParameterError

MANIFEST = "manifest.json"


def parts_dir(out: Path) -> Path:
    return out.with_name(out.name + ".parts")


def write_atomic(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def create(directory: Path, manifest: dict) -> None:
    """Start a fresh checkpoint directory (rank 0)."""
    directory.mkdir(parents=True, exist_ok=True)
    write_atomic(directory / MANIFEST, json.dumps(manifest, indent=1).encode())


def load(directory: Path, manifest: dict, dtype: np.dtype) -> np.ndarray:
    """Records already finished in ``directory`` (rank 0, on --resume).

    Refuses a checkpoint made for another grid or other options, naming what differs.
    """
    try:
        old = json.loads((directory / MANIFEST).read_text())
    except FileNotFoundError:
        raise ParameterError(f"{directory}: no {MANIFEST}; not a stemsweep checkpoint") from None
    except (OSError, ValueError) as e:
        raise ParameterError(f"{directory}/{MANIFEST} unreadable: {e}") from None
    for key, what in (("grid_digest", "grid"), ("options_digest", "model options"),
                      ("record_dtype", "record layout")):
        if old.get(key) != manifest.get(key):
            raise ParameterError(
                f"checkpoint {directory} was made with a different {what} "
                f"({old.get(key)} vs {manifest.get(key)}); refusing to mix results — "
                "rerun with the original grid and options, or use --force to start over")
    chunks = []
    for path in sorted(directory.glob("part-*.npy")):
        arr = np.load(path, allow_pickle=False)
        if arr.dtype != dtype:
            raise ParameterError(f"{path}: record layout differs from this run's")
        chunks.append(arr)
    if not chunks:
        return np.zeros(0, dtype=dtype)
    allrec = np.concatenate(chunks)
    _, first = np.unique(allrec["case"], return_index=True)
    return allrec[np.sort(first)]


def remove(directory: Path) -> None:
    shutil.rmtree(directory, ignore_errors=True)


class PartWriter:
    """Buffers one rank's finished records and writes them as part files at least every
    ``interval`` seconds (and on ``flush``)."""

    def __init__(self, directory: Optional[Path], run_id: str, rank: int, dtype: np.dtype,
                 interval: float = 2.0) -> None:
        self.directory = directory
        self.prefix = f"part-{run_id}-r{rank:05d}"
        self.dtype = dtype
        self.interval = interval
        self.buffer: list[np.ndarray] = []
        self.seq = 0
        self.last = time.monotonic()

    def add(self, rec: np.ndarray) -> None:
        self.buffer.append(rec)
        if time.monotonic() - self.last >= self.interval:
            self.flush()

    def flush(self) -> None:
        self.last = time.monotonic()
        if not self.buffer or self.directory is None:
            return
        arr = np.concatenate(self.buffer)
        path = self.directory / f"{self.prefix}-{self.seq:06d}.npy"
        bio = io.BytesIO()
        np.save(bio, arr, allow_pickle=False)
        write_atomic(path, bio.getvalue())
        self.seq += 1
        self.buffer.clear()
