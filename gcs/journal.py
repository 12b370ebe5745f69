"""The GCS's three logs (docs/design.md §7): thesis-style console lines, a JSON-lines journal, SQLite.

Why one place: each event is reported once, by name, and lands in all three, so the
campaign runner and the dashboard can rely on the journal names documented in docs/gcs.md.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import IO, Any

from acw.journal import JournalFile
from acw.tasks import AcwType, Assignment, Task, TaskType

NODE = "/task_planner"


def console(level: str, text: str, stream: IO[str] | None = None) -> None:
    """`[ INFO] [/task_planner]: [beaconCallback] New Agent connected: uav_1` (thesis ch. 5)."""
    tag = {"INFO": " INFO", "WARN": " WARN", "ERROR": "ERROR"}.get(level, level)
    print(f"[{tag}] [{NODE}]: {text}", file=stream or sys.stdout, flush=True)


def describe_task(task: Task, humans: dict[str, Any], tools: dict[str, Any], tool_pos: Callable[[str], Any]) -> str:
    """The multi-line task description of Codes 5.1 and 5.10."""
    if task.type is TaskType.DELIVER:
        mass = tools[task.tool].mass if task.tool in tools else 0
        tp = tool_pos(task.tool) if task.tool in tools else (0, 0, 0)
        hp = humans.get(task.human, (0, 0, 0))
        return (f"  {task.id}: Deliver\n    Tool: {task.tool} ({mass:g}kg): {_p(tp)}\n"
                f"    Human Target: {task.human}: {_p(hp)}")
    if task.type is TaskType.INSPECT:
        pts = " ".join(f"({x:g}, {y:g}, {z:g})" for x, y, z in task.waypoints)
        return f"  {task.id}: Inspect\n    Positions: {pts}\n    Agent List:"
    if task.type is TaskType.MONITOR:
        hp = humans.get(task.human, (0, 0, 0))
        return (f"  {task.id}: Monitor ({task.distance:g}, {task.number})\n"
                f"    Human Target: {task.human}: {_p(hp)}\n    Agent List:")
    return f"  {task.describe()}"


def _p(p: Sequence[float]) -> str:
    return ", ".join(f"{c:g}" for c in p)


def allocation_lines(queues: Sequence[tuple[str, AcwType, Sequence[Assignment]]]) -> list[str]:
    """Code 5.12's `[performTaskAllocation] Tasks Allocated:` block, one entry per agent."""
    out = ["[performTaskAllocation] Tasks Allocated:"]
    for aid, atype, queue in queues:
        body = [f"[performTaskAllocation] Agent id: {aid}", f"    Agent type: {atype.thesis_name}",
                f"    Task list: ({len(queue)} tasks)"]
        body += [f"        {e.id}: {e.type.thesis_name}" for e in queue]
        out.append("\n".join(body))
    return out


class Journal:
    """JSON-lines file (one object per event, acw.journal's stamps: `t` sim, `wall` wall)
    plus the store's events table."""

    def __init__(self, path: str | Path | None, store: Any = None, sim_now: Callable[[], float] | None = None) -> None:
        self.file = JournalFile(path)
        self.store = store
        self.sim_now = sim_now or (lambda: 0.0)
        self.listeners: list[Callable[[dict[str, Any]], None]] = []

    def event(self, name: str, **data: Any) -> dict[str, Any]:
        sim = self.sim_now()
        rec = self.file.stamp(sim, {"event": name, **data})
        if self.store is not None:
            rec["seq"] = self.store.append_event(name, data, sim)
        self.file.write(rec)
        for fn in list(self.listeners):
            try:
                fn(rec)
            except Exception:  # a broken listener must never stop the GCS
                pass
        return rec

    def close(self) -> None:
        self.file.close()
