"""The companion's three logs (DESIGN §7): thesis-style console lines, a JSON-lines event
journal, and the BT transition log.

Console lines follow the thesis's ROS output (Codes 5.1-5.9) so a run reads like the thesis:
``[ INFO] [/uav_1/agent]: [Recharge] Calling take_off``.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any, Callable, TextIO


class AgentLog:
    def __init__(
        self,
        agent_id: str,
        now: Callable[[], float],
        *,
        journal: Path | None = None,
        stream: TextIO | None = None,
    ) -> None:
        self.agent_id = agent_id
        self.now = now
        self.stream = stream if stream is not None else sys.stdout
        self._journal: TextIO | None = None
        if journal is not None:
            journal.parent.mkdir(parents=True, exist_ok=True)
            self._journal = open(journal, "a", buffering=1)
        self.lines: list[str] = []  # every console line, for tests and the final report
        self.listeners: list[Callable[[str, dict[str, Any]], None]] = []

    # -- console -------------------------------------------------------------------

    def _line(self, level: str, text: str) -> None:
        line = f"[{level:>5}] [/{self.agent_id}/agent]: {text}"
        self.lines.append(text)
        try:
            print(line, file=self.stream, flush=True)
        except (BrokenPipeError, ValueError):
            pass
        self.event("console", level=level.strip().lower(), text=text)

    def info(self, tag: str, text: str) -> None:
        """One readable line, `[tag] text`, as the thesis's nodes print."""
        self._line("INFO", f"[{tag}] {text}" if tag else text)

    def warn(self, tag: str, text: str) -> None:
        self._line("WARN", f"[{tag}] {text}" if tag else text)

    def error(self, tag: str, text: str) -> None:
        self._line("ERROR", f"[{tag}] {text}" if tag else text)

    # -- journal -------------------------------------------------------------------

    def event(self, name: str, **fields: Any) -> None:
        """One JSON line: sim time, wall time, agent, event name and its fields."""
        record = {"t": round(self.now(), 3), "wall": round(time.time(), 3), "agent": self.agent_id, "event": name}
        record.update(fields)
        if self._journal is not None:
            try:
                self._journal.write(json.dumps(record, default=str) + "\n")
            except ValueError:
                pass
        for fn in list(self.listeners):
            fn(name, record)

    def close(self) -> None:
        if self._journal is not None:
            self._journal.close()
            self._journal = None


class TransitionLog:
    """BT transitions, one line each, like BehaviorTree.CPP's StdCoutLogger:
    ``[  12.300] GoNearWP (uid 14): IDLE -> RUNNING``."""

    def __init__(self, path: Path | None) -> None:
        self._f: TextIO | None = None
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            self._f = open(path, "w", buffering=1)

    def write(self, t: float, uid: int, name: str, old: str, new: str) -> None:
        if self._f is not None:
            self._f.write(f"[{t:9.3f}] {name} (uid {uid}): {old} -> {new}\n")

    def close(self) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None
