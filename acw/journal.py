"""The one JSON-lines journal writer of every process (GCS, companions, stub).

One JSON object per line, written and flushed at once so a reader following the file
(campaign runner, tests) sees each event as it happens. Every record starts with the same
two stamps, whatever the process:

    {"t": sim seconds (3 decimals), "wall": Unix seconds (6 decimals), ...the process's fields}

The process's own fields follow (`event`, and `proc`, `agent`, `vehicle`, `seq` …). The
caller passes the sim time of each record; the wall clock is passed in (default
time.time), so tests can fix both. An edge module: it writes a file, the domain core
never calls it.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import IO, Any


def json_default(o: Any) -> Any:
    """What json cannot write by itself: sets as lists, anything else as its str()."""
    if isinstance(o, (set, frozenset)):
        return list(o)
    return str(o)


def read_records(path: str | Path, event: str | None = None) -> list[dict[str, Any]]:
    """Every record of a journal (only those of `event` if given); a missing file has none and
    a line still being written is skipped, so a reader may follow a running process."""
    p = Path(path)
    if not p.exists():
        return []
    out = []
    for line in p.read_text(encoding="utf-8").splitlines():
        try:
            rec = json.loads(line)
        except ValueError:
            continue
        if isinstance(rec, dict) and (event is None or rec.get("event") == event):
            out.append(rec)
    return out


class JournalFile:
    """Appends stamped records to `path` (None: records are stamped but written nowhere)."""

    def __init__(self, path: str | Path | None, *, wall_clock: Callable[[], float] = time.time) -> None:
        self.path = Path(path) if path is not None else None
        self.wall_clock = wall_clock
        self._f: IO[str] | None = None
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._f = self.path.open("a", encoding="utf-8")

    def stamp(self, sim_time: float, fields: Mapping[str, Any]) -> dict[str, Any]:
        """The record `fields` would be journaled as: `t` (sim) and `wall` first."""
        return {"t": round(sim_time, 3), "wall": round(self.wall_clock(), 6), **fields}

    def write(self, record: Mapping[str, Any]) -> None:
        """One line, flushed. After close() (or with no file) nothing is written."""
        if self._f is None:
            return
        try:
            self._f.write(json.dumps(record, default=json_default) + "\n")
            self._f.flush()
        except ValueError:  # the file was closed under us (shutdown): the record is lost, not the process
            pass

    def append(self, sim_time: float, fields: Mapping[str, Any]) -> dict[str, Any]:
        """Stamp `fields` and write them; returns the record written."""
        record = self.stamp(sim_time, fields)
        self.write(record)
        return record

    def close(self) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None
