"""The stub's JSON-lines event journal (docs/design.md §7): acw.journal's records, `proc: "sitl"`.

Also mirrors each event to the console log in the readable style of the thesis's
feedback messages, e.g. ``[uav_3] battery dead at (10.0, 10.0, 4.2)``.
"""

from __future__ import annotations

import logging
from pathlib import Path
from typing import Any

from acw.journal import JournalFile

log = logging.getLogger("acw.sitl")

_QUIET = {"param", "partner"}  # journaled, but only debug on the console
_LOUD = {"pad_shared"}  # two vehicles on one pad: a warning on the console


class Journal:
    def __init__(self, path: Path | None) -> None:
        self.path = path
        self._file = JournalFile(path)
        self.events: list[dict[str, Any]] = []  # kept in memory too (tests, status)

    def write(self, sim_time: float, event: dict[str, Any]) -> None:
        rec = self._file.stamp(sim_time, {"proc": "sitl", **event})
        self.events.append(rec)
        if len(self.events) > 10000:
            del self.events[:5000]
        self._file.write(rec)
        kind = event.get("event")
        level = logging.DEBUG if kind in _QUIET else logging.WARNING if kind in _LOUD else logging.INFO
        if log.isEnabledFor(level):
            log.log(level, "%s", readable(rec))

    def close(self) -> None:
        self._file.close()


def readable(rec: dict[str, Any]) -> str:
    who = rec.get("vehicle", "stub")
    kind = rec.get("event", "?")
    rest = {k: v for k, v in rec.items() if k not in ("t", "wall", "proc", "vehicle", "event")}
    if "pos" in rest:
        p = rest.pop("pos")
        rest["at"] = "(" + ", ".join(f"{c:.1f}" for c in p) + ")"
    details = " ".join(f"{k}={v}" for k, v in rest.items())
    return f"[{who}] t={rec.get('t', 0):.1f}s {kind.replace('_', ' ')} {details}".rstrip()
