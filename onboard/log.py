"""The companion's three logs (docs/design.md §7): thesis-style console lines, a JSON-lines event
journal, and the BT transition log.

Console lines follow the thesis's ROS output (Codes 5.1-5.9) so a run reads like the thesis:
``[ INFO] [/uav_1/agent]: [Recharge] Calling take_off``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any, TextIO

from acw.journal import JournalFile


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
        self._journal = JournalFile(journal)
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

    def event(self, name: str, /, **fields: Any) -> None:
        """One JSON line (acw.journal): sim time, wall time, agent, event name and its fields."""
        record = self._journal.append(self.now(), {"agent": self.agent_id, "event": name, **fields})
        for fn in list(self.listeners):
            fn(name, record)

    def close(self) -> None:
        self._journal.close()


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
