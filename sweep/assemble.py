"""The end of a run on rank 0: the checkpoint's part files -> the cube, one slab at a time,
and the counts the summary prints.

Memory: one slab's records and values (``cube.SLAB_CASES`` cells, about 60 MB at 16
contacts) whatever the number of cases; the part files are read slab by slab
(``checkpoint.slab_index`` lists the folder once).
"""
from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import checkpoint, records
from .cube import Layout, slab_values
from .cube_file import CubeFile

PENDING_MESSAGE = "pending: computed in another part"
BAD = tuple(records.STATUS_CODE[s] for s in ("failed", "unstable", "unresolved"))
MAX_LISTED = 10


class MissingRecords(Exception):
    """Cases the cube must hold have no trusted record (a bug, or parts removed by hand)."""


@dataclass
class Tally:
    """Counts over every record of the cube, for the summary and the attributes."""

    N0: int                                  # the first N of error control
    status: Counter = field(default_factory=Counter)
    group: Counter = field(default_factory=Counter)
    zone: Counter = field(default_factory=Counter)
    final_N: Counter = field(default_factory=Counter)
    checked: int = 0                         # cases under error control
    not_met: int = 0                         # ... whose estimate stayed above dp_tolerance
    refined: int = 0                         # ... refined beyond N0
    changed: int = 0                         # ... whose status changed under refinement
    bad: list = field(default_factory=list)  # the first MAX_LISTED failed/unstable/unresolved
    bad_count: int = 0

    def add(self, rec: np.ndarray) -> None:
        self.status.update(records.STATUSES[s] for s in rec["status"])
        ended = rec["status"] <= 1
        self.group.update(records.GROUPS[g] for g in rec["group"][ended])
        self.zone.update(records.ZONES[z] for z in rec["zone"][ended])
        sim = rec[(rec["status"] <= 3) & (rec["dp_converged"] >= 0)]
        self.checked += len(sim)
        self.final_N.update(int(n) for n in sim["N"])
        self.not_met += int(np.sum(sim["dp_converged"] == 0))
        self.refined += int(np.sum(sim["N"] > self.N0))
        self.changed += int(np.sum(sim["status_changed"] == 1))
        bad = rec[np.isin(rec["status"], BAD)]
        self.bad_count += len(bad)
        self.bad += [(int(r["case"]), records.STATUSES[r["status"]], r["message"].decode())
                     for r in bad[:MAX_LISTED - len(self.bad)]]


def assemble(parts, manifest: dict, layout: Layout, expected: np.ndarray, kept: np.ndarray,
             out, attrs: dict[str, Any], N0: int, ensemble: bool) -> Tally:
    """Write the cube ``out`` from the part files in ``parts``: the records of the cases
    ``expected`` (sorted flat indices); the other ``kept`` cases are pending (a part of a
    job array).  Raises MissingRecords naming the cases without a record; OSError /
    RuntimeError of netCDF when the file cannot be written (nothing is left behind)."""
    dtype = records.record_dtype(layout.max_contacts)
    index = checkpoint.slab_index(parts, manifest)
    tally = Tally(N0)
    cube = CubeFile(out, layout, attrs)
    try:
        for k in range(layout.slabs):
            lo, hi = layout.slab_range(k)
            want = layout.in_slab(k, expected)
            rec = checkpoint.slab_records(index.get(k, []), manifest, dtype, k,
                                          layout.slab_cases)
            rec = rec[np.isin(rec["case"], want)]
            missing = np.setdiff1d(want, rec["case"])
            if len(missing):
                raise MissingRecords(f"{len(missing)} cases have no record (first: "
                                   f"{missing[:5]})")
            others = np.setdiff1d(layout.in_slab(k, kept), want)
            cube.write(lo, hi, slab_values(layout, rec, lo, hi, others, PENDING_MESSAGE))
            tally.add(rec)
        final = {}
        if ensemble:
            final = {"ensemble_refined_cases": tally.refined,
                     "ensemble_status_changed_cases": tally.changed}
        cube.finish(final)
    except BaseException:
        cube.abandon()
        raise
    return tally
