"""Checkpoint of finished records, so an interrupted sweep loses at most a few seconds.

Layout: ``<out>.parts/manifest.json`` (what run the records belong to: the grid and
options digests, the record layout, the cube's slab size) and immutable part files
``part-<key>-<run>-r<rank>-s<slab>-<seq>-<crc>.npy``, each a structured array of the
records of one slab of the cube (``sweep/cube.py``).  Every rank writes its own files, so
there is no rank-0 bottleneck; a file is written under a temporary name and renamed into
place, so a killed rank leaves either a whole file or none.  The cube is assembled from
them slab by slab (``sweep/assemble.py``), and a resume reads only their case indices, so
no process ever holds the records of the whole run.

Each part file names what it belongs to and vouches for its own bytes: ``key`` is a digest
of the manifest's grid, options and record layout, ``crc`` the CRC-32 of the key and the
file's bytes.  So resuming trusts a part only if it is ours and whole, with or without the
manifest: a truncated or garbled file, a part of another grid or other options dropped
into the folder, or one renamed to look like ours, is set aside (reported in one line) and
its cases are recomputed.  A case found twice (a rank killed between writing and
reporting) has the same physics both times; the first copy is kept.
"""
from __future__ import annotations

import hashlib
import io
import json
import os
import re
import shutil
import time
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Optional

import numpy as np

from kernel import ParameterError

from . import faults
from .lock import pid_alive

MANIFEST = "manifest.json"
_PART = re.compile(r"^part-(?P<key>[0-9a-f]{12})-.+-s(?P<slab>\d{6})-\d{6}-(?P<crc>[0-9a-f]{8})"
                   r"\.npy$")
_TMP = re.compile(r"^\..+\.tmp(?P<pid>\d+)$")


def parts_dir(out: Path) -> Path:
    return out.with_name(out.name + ".parts")


def manifest_key(manifest: dict) -> str:
    """12 hex digits naming the grid, options, record layout and slab size of
    ``manifest``."""
    text = json.dumps([manifest[k] for k in ("grid_digest", "options_digest", "record_dtype")]
                      + ([manifest["slab_cases"]] if "slab_cases" in manifest else []))
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _crc(key: str, data: bytes) -> str:
    return f"{zlib.crc32(data, zlib.crc32(key.encode())):08x}"


def temp_name(path: Path) -> Path:
    """The temporary name ``path`` is written under before its rename (``remove_stale_temps``
    knows the pattern)."""
    return path.with_name(f".{path.name}.tmp{os.getpid()}")


def write_atomic(path: Path, data: bytes, rank: int = 0) -> None:
    """Write ``data`` to ``path`` all or nothing; on an error (disk full, I/O error) the
    temporary file is removed and the error raised, ``path`` untouched."""
    tmp = temp_name(path)
    try:
        with open(tmp, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        faults.at("flush", rank)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def remove_stale_temps(directory: Path, prefix: str = "") -> int:
    """Remove temporary files (``.NAME.tmpPID``) left in ``directory`` by killed processes
    of this host (their pid is gone); returns how many.  Called under the run's lock."""
    n = 0
    if not directory.is_dir():
        return 0
    for p in directory.iterdir():
        m = _TMP.match(p.name)
        if not m or not p.name.startswith("." + prefix):
            continue
        pid = int(m["pid"])
        if pid != os.getpid() and pid_alive(pid):
            continue
        p.unlink(missing_ok=True)
        n += 1
    return n


def create(directory: Path, manifest: dict) -> None:
    """Start a fresh checkpoint directory, or put the manifest back (rank 0)."""
    directory.mkdir(parents=True, exist_ok=True)
    write_atomic(directory / MANIFEST, json.dumps(manifest, indent=1).encode())


@dataclass
class Found:
    """What ``load`` found in a checkpoint folder: the cases of the trusted part files
    (indices only: the records stay on disk until the cube is assembled) and what was set
    aside, for the one-line report."""

    cases: np.ndarray
    trusted_files: int = 0
    manifest: str = "ok"                        # ok | missing | unreadable
    damaged: list[str] = field(default_factory=list)
    foreign: list[str] = field(default_factory=list)
    duplicates: int = 0

    def line(self, directory: Path, todo: int) -> str:
        parts = [f"resume from {directory}: {self.trusted_files} part file(s) trusted "
                 f"({len(self.cases)} cases)"]
        if self.damaged:
            parts.append(f"{len(self.damaged)} damaged set aside ({_names(self.damaged)})")
        if self.foreign:
            parts.append(f"{len(self.foreign)} of another grid/options set aside "
                         f"({_names(self.foreign)})")
        if self.manifest != "ok":
            parts.append(f"manifest {self.manifest} (rewritten)")
        if self.duplicates:
            parts.append(f"{self.duplicates} case(s) found twice (first copy kept)")
        parts.append(f"{todo} case(s) to compute")
        return "; ".join(parts)


def _names(items: list[str], most: int = 3) -> str:
    return ", ".join(items[:most]) + (f", ... {len(items) - most} more" if len(items) > most
                                      else "")


def _read_part(path: Path, key: str, dtype: np.dtype) -> tuple[Optional[np.ndarray], str]:
    """The records of part file ``path`` if it is whole and of ``key``: (records, "");
    otherwise (None, "damaged: why") or (None, "foreign")."""
    m = _PART.match(path.name)
    if m is None:
        return None, "damaged: not a part file name"
    if m["key"] != key:
        return None, "foreign"
    try:
        data = path.read_bytes()
    except OSError as e:
        return None, f"damaged: {e.strerror}"
    if _crc(key, data) != m["crc"]:
        return None, "damaged: checksum"
    try:
        arr = np.load(io.BytesIO(data), allow_pickle=False)
    except (ValueError, OSError, EOFError):
        return None, "damaged: unreadable"
    if arr.dtype != dtype or arr.ndim != 1:
        return None, "damaged: record layout"
    return arr, ""


def load(directory: Path, manifest: dict, dtype: np.dtype,
         expected: Optional[np.ndarray] = None) -> Found:
    """The cases already finished in ``directory`` (rank 0, on --resume) that can be
    trusted.  One part file is in memory at a time.

    Refuses a folder whose manifest names another grid or other options (the command is
    not the one that made it).  Part files that are damaged, of another grid or options,
    or hold cases outside ``expected`` are set aside and reported, never mixed in.
    """
    found = Found(np.zeros(0, dtype=np.int64))
    try:
        old = json.loads((directory / MANIFEST).read_text())
        if not isinstance(old, dict):
            raise ValueError("not a JSON object")
    except FileNotFoundError:
        old, found.manifest = None, "missing"
    except (OSError, ValueError) as e:
        old, found.manifest = None, f"unreadable ({type(e).__name__})"
    if old is not None:
        for key, what in (("grid_digest", "grid"), ("options_digest", "model options"),
                          ("record_dtype", "record layout")):
            if old.get(key) != manifest.get(key):
                raise ParameterError(
                    f"checkpoint {directory} was made with a different {what} "
                    f"({old.get(key)} vs {manifest.get(key)}); refusing to mix results — "
                    "rerun with the original grid and options, or use --force to start over")
    ours = manifest_key(manifest)
    chunks = []
    for path in sorted(directory.glob("part-*.npy")):
        arr, why = _read_part(path, ours, dtype)
        if arr is not None and expected is not None and not np.isin(arr["case"], expected).all():
            arr, why = None, "foreign"
        if arr is None:
            if why == "foreign":
                found.foreign.append(path.name)
            else:
                found.damaged.append(f"{path.name}: {why.removeprefix('damaged: ')}")
            continue
        chunks.append(arr["case"].copy())
        found.trusted_files += 1
    if chunks:
        cases = np.concatenate(chunks)
        found.cases = np.unique(cases)
        found.duplicates = len(cases) - len(found.cases)
    return found


def slab_index(directory: Path, manifest: dict) -> dict[int, list[Path]]:
    """The part files of ``manifest``'s run in ``directory`` by slab (one listing of the
    folder for the whole assembly)."""
    key = manifest_key(manifest)
    out: dict[int, list[Path]] = {}
    for path in sorted(directory.glob(f"part-{key}-*.npy")):
        m = _PART.match(path.name)
        if m is not None:
            out.setdefault(int(m["slab"]), []).append(path)
    return out


def slab_records(paths: list[Path], manifest: dict, dtype: np.dtype, slab: int,
                 slab_cases: int) -> np.ndarray:
    """The trusted records of slab ``slab`` (flat indices [slab * slab_cases, (slab + 1) *
    slab_cases)) in its part files ``paths`` (``slab_index``): those that are ours, whole
    and hold only cases of it; a case found twice once, its first copy."""
    key = manifest_key(manifest)
    chunks = []
    for path in paths:
        arr, _ = _read_part(path, key, dtype)
        if arr is not None and np.all(arr["case"] // slab_cases == slab):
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
    ``interval`` seconds, when MAX_BUFFER records are waiting, and on ``flush``.  A part
    holds the records of one slab of the cube (``cube.Layout.slab_cases`` flat indices), so
    the cube can be assembled one slab at a time; a flush writes one part per slab it
    holds.  A flush that fails (disk full, I/O error) keeps the records not yet written in
    the buffer and raises; the part files written before stay."""

    MAX_BUFFER = 4096          # records (7 MB at 16 contacts): the most a rank holds

    def __init__(self, directory: Optional[Path], run_id: str, rank: int, dtype: np.dtype,
                 interval: float = 2.0, key: str = "0" * 12, slab_cases: int = 1 << 62) -> None:
        self.directory = directory
        self.key = key
        self.prefix = f"part-{key}-{run_id}-r{rank:05d}"
        self.rank = rank
        self.dtype = dtype
        self.interval = interval
        self.slab_cases = slab_cases
        self.buffer: list[np.ndarray] = []
        self.seq = 0
        self.last = time.monotonic()

    def add(self, rec: np.ndarray) -> None:
        self.buffer.append(rec)
        if time.monotonic() - self.last >= self.interval or len(self.buffer) >= self.MAX_BUFFER:
            self.flush()

    def flush(self) -> None:
        self.last = time.monotonic()
        if not self.buffer or self.directory is None:
            return
        arr = np.concatenate(self.buffer)
        slab = arr["case"] // self.slab_cases
        for k in np.unique(slab):
            bio = io.BytesIO()
            np.save(bio, arr[slab == k], allow_pickle=False)
            data = bio.getvalue()
            path = self.directory / (f"{self.prefix}-s{int(k):06d}-{self.seq:06d}-"
                                     f"{_crc(self.key, data)}.npy")
            try:
                write_atomic(path, data, self.rank)
            except BaseException:
                self.buffer = [arr[slab >= k]]      # the slabs written stay written
                raise
            self.seq += 1
        self.buffer.clear()
