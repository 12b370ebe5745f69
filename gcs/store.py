"""SQLite persistence of the GCS (docs/design.md §7): tasks, the plan, humans and the event journal.

Why: "no task acknowledged to an operator is ever lost" (docs/gcs.md). Every intake is
committed here *before* its acknowledgement leaves the GCS; `acw gcs` restarted on the
same file after a kill -9 resumes with every unfinished task, in arrival order.

WAL mode with synchronous=NORMAL: a committed transaction survives the death of the
process (what kill -9 tests); only a power loss may drop the very last commits.
"""

from __future__ import annotations

import json
import sqlite3
import time
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from acw.geometry import Vec3
from acw.tasks import IntakeResult, Task, TaskState, TaskType, merge_task

SCHEMA = """
CREATE TABLE IF NOT EXISTS tasks (
    id TEXT PRIMARY KEY,
    arrival INTEGER NOT NULL,          -- order of arrival (Code 4.7 allocates in this order)
    type TEXT NOT NULL,
    data TEXT NOT NULL,                -- Task.to_dict() as JSON
    state TEXT NOT NULL,
    agents TEXT NOT NULL DEFAULT '[]', -- agents holding it in the current plan
    done TEXT NOT NULL DEFAULT '[]',   -- inspect: waypoints already reported done
    reason TEXT NOT NULL DEFAULT '',
    created REAL NOT NULL,
    updated REAL NOT NULL
);
CREATE INDEX IF NOT EXISTS tasks_arrival ON tasks(arrival);
CREATE TABLE IF NOT EXISTS plan (
    id INTEGER PRIMARY KEY CHECK (id = 1),
    version INTEGER NOT NULL,
    data TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS humans (
    id TEXT PRIMARY KEY,
    x REAL NOT NULL, y REAL NOT NULL, z REAL NOT NULL
);
CREATE TABLE IF NOT EXISTS events (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    wall REAL NOT NULL,
    sim REAL NOT NULL,
    name TEXT NOT NULL,
    data TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS meta (
    key TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
"""


@dataclass
class StoredTask:
    """A task as the GCS tracks it: the operator's task plus its life-cycle."""

    task: Task
    arrival: int
    state: TaskState
    agents: tuple[str, ...] = ()
    done: tuple[Vec3, ...] = ()
    reason: str = ""

    @property
    def id(self) -> str:
        return self.task.id

    def remaining(self) -> Task:
        """The task the planner should still plan: inspections without done waypoints.

        The original code overwrote the stored waypoint list at every replan (the cause of
        the thesis's Code 5.12 showing one inspector); here the operator's task is kept and only a view is derived.
        """
        if self.task.type is not TaskType.INSPECT or not self.done:
            return self.task
        done = set(self.done)
        left = tuple(w for w in self.task.waypoints if w not in done)
        return Task(self.task.id, self.task.type, waypoints=left) if left else self.task


def task_from_stored(d: dict[str, Any]) -> Task:
    """Rebuild a Task from its own to_dict() output (already validated at intake)."""
    t = TaskType(d["type"])
    return Task(
        d["id"], t,
        waypoints=tuple(tuple(float(c) for c in w) for w in d.get("waypoints", ())),  # type: ignore[misc]
        human=d.get("human", ""), distance=float(d.get("distance", 0.0)), number=int(d.get("number", 0)),
        tool=d.get("tool", ""), pad=d.get("pad", ""), target_level=float(d.get("target_level", 0.0)),
    )


class Store:
    def __init__(self, path: str | Path = ":memory:") -> None:
        self.path = str(path)
        if self.path != ":memory:":
            Path(self.path).parent.mkdir(parents=True, exist_ok=True)
        self.db = sqlite3.connect(self.path, isolation_level=None)  # explicit transactions
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")
        self.db.executescript(SCHEMA)

    def close(self) -> None:
        self.db.close()

    # -- tasks ---------------------------------------------------------------------

    def _next_arrival(self) -> int:
        row = self.db.execute("SELECT COALESCE(MAX(arrival), 0) + 1 FROM tasks").fetchone()
        return int(row[0])

    def get(self, task_id: str) -> StoredTask | None:
        row = self.db.execute(
            "SELECT data, arrival, state, agents, done, reason FROM tasks WHERE id = ?", (task_id,)
        ).fetchone()
        return _row(row) if row else None

    def intake(self, task: Task) -> tuple[IntakeResult, StoredTask | None]:
        """Code 4.2, durably: returns the answer and the unfinished task it replaced/updated.

        A finished task with the same id is treated as absent (its id is reused: a new
        task). Same type keeps the arrival order; another type goes to the back, like
        deleting the old task and adding a new one.
        """
        now = time.time()
        old = self.get(task.id)
        live = old if old and not old.state.final else None
        result = merge_task(live.task if live else None, task)
        with self._tx():
            if result is IntakeResult.UPDATED and live:
                # New parameters, the same progress: waypoints already imaged that the update
                # keeps stay done (nobody flies to them again).
                kept = set(task.waypoints)
                done = [list(w) for w in live.done if w in kept]
                self.db.execute(
                    "UPDATE tasks SET data = ?, done = ?, updated = ? WHERE id = ?",
                    (json.dumps(task.to_dict()), json.dumps(done), now, task.id),
                )
            else:
                self.db.execute("DELETE FROM tasks WHERE id = ?", (task.id,))
                self.db.execute(
                    "INSERT INTO tasks (id, arrival, type, data, state, created, updated) VALUES (?, ?, ?, ?, ?, ?, ?)",
                    (task.id, self._next_arrival(), task.type.value, json.dumps(task.to_dict()),
                     TaskState.PENDING.value, now, now),
                )
        return result, live

    def set_state(self, task_id: str, state: TaskState, reason: str = "") -> None:
        with self._tx():
            self.db.execute(
                "UPDATE tasks SET state = ?, reason = ?, updated = ? WHERE id = ?",
                (state.value, reason, time.time(), task_id),
            )

    def mark_done_waypoints(self, task_id: str, waypoints: Iterable[Vec3]) -> StoredTask | None:
        """Add `waypoints` to an inspection's done ones (committed when this returns, unless
        inside an outer transaction); only waypoints of the task count, each once."""
        st = self.get(task_id)
        if st is None:
            return None
        planned = set(st.task.waypoints)
        done = list(dict.fromkeys(list(st.done) + [w for w in (tuple(w) for w in waypoints) if w in planned]))
        with self._tx():
            self.db.execute("UPDATE tasks SET done = ?, updated = ? WHERE id = ?",
                            (json.dumps([list(w) for w in done]), time.time(), task_id))
        return self.get(task_id)

    def set_assignment(self, states: dict[str, tuple[TaskState, tuple[str, ...], str]]) -> None:
        """After a replan: each live task's state, the agents holding it and the pending reason."""
        now = time.time()
        with self._tx():
            for tid, (state, agents, reason) in states.items():
                self.db.execute(
                    "UPDATE tasks SET state = ?, agents = ?, reason = ?, updated = ? WHERE id = ?",
                    (state.value, json.dumps(list(agents)), reason, now, tid),
                )

    def tasks(self, *, live_only: bool = True) -> list[StoredTask]:
        """Tasks in arrival order; unfinished ones only unless live_only is False."""
        rows = self.db.execute(
            "SELECT data, arrival, state, agents, done, reason FROM tasks ORDER BY arrival"
        ).fetchall()
        out = [_row(r) for r in rows]
        return [t for t in out if not t.state.final] if live_only else out

    # -- plan, humans, meta ----------------------------------------------------------

    def save_plan(self, version: int, data: dict[str, Any]) -> None:
        with self._tx():
            self.db.execute(
                "INSERT INTO plan (id, version, data) VALUES (1, ?, ?) "
                "ON CONFLICT(id) DO UPDATE SET version = excluded.version, data = excluded.data",
                (version, json.dumps(data)),
            )

    def load_plan(self) -> tuple[int, dict[str, Any]] | None:
        row = self.db.execute("SELECT version, data FROM plan WHERE id = 1").fetchone()
        return (int(row[0]), json.loads(row[1])) if row else None

    def set_human(self, hid: str, pos: Vec3) -> None:
        with self._tx():
            self.db.execute(
                "INSERT INTO humans (id, x, y, z) VALUES (?, ?, ?, ?) "
                "ON CONFLICT(id) DO UPDATE SET x = excluded.x, y = excluded.y, z = excluded.z",
                (hid, *pos),
            )

    def humans(self) -> dict[str, Vec3]:
        return {r[0]: (r[1], r[2], r[3]) for r in self.db.execute("SELECT id, x, y, z FROM humans")}

    def get_meta(self, key: str, default: str = "") -> str:
        row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        return row[0] if row else default

    def set_meta(self, key: str, value: Any) -> None:
        with self._tx():
            self.db.execute(
                "INSERT INTO meta (key, value) VALUES (?, ?) ON CONFLICT(key) DO UPDATE SET value = excluded.value",
                (key, str(value)),
            )

    def next_counter(self, key: str) -> int:
        """A counter that keeps growing across restarts (queue and plan versions)."""
        with self._tx():
            row = self.db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
            n = int(row[0]) + 1 if row else 1
            self.db.execute(
                "INSERT INTO meta (key, value) VALUES (?, ?) ON CONFLICT(key) DO UPDATE SET value = excluded.value",
                (key, str(n)),
            )
        return n

    # -- events ----------------------------------------------------------------------

    def append_event(self, name: str, data: dict[str, Any], sim: float = 0.0) -> int:
        with self._tx():
            cur = self.db.execute(
                "INSERT INTO events (wall, sim, name, data) VALUES (?, ?, ?, ?)",
                (time.time(), sim, name, json.dumps(data, default=str)),
            )
        return int(cur.lastrowid or 0)

    def events(self, since: int = 0, limit: int = 1000) -> list[dict[str, Any]]:
        rows = self.db.execute(
            "SELECT seq, wall, sim, name, data FROM events WHERE seq > ? ORDER BY seq LIMIT ?", (since, limit)
        ).fetchall()
        return [{"seq": r[0], "t": r[2], "wall": r[1], "event": r[3], **json.loads(r[4])} for r in rows]

    # -- helpers ---------------------------------------------------------------------

    class _Tx:
        def __init__(self, db: sqlite3.Connection) -> None:
            self.db = db
            self.outer = False

        def __enter__(self) -> None:
            self.outer = not self.db.in_transaction
            if self.outer:
                self.db.execute("BEGIN IMMEDIATE")

        def __exit__(self, exc_type: Any, *_: Any) -> None:
            if self.outer:
                self.db.execute("ROLLBACK" if exc_type else "COMMIT")

    def _tx(self) -> Store._Tx:
        return Store._Tx(self.db)

    def transaction(self) -> Store._Tx:
        """Group several writes into one commit (one fsync) — e.g. an intake and its event."""
        return Store._Tx(self.db)


def _row(row: tuple) -> StoredTask:
    data, arrival, state, agents, done, reason = row
    return StoredTask(
        task_from_stored(json.loads(data)), int(arrival), TaskState(state),
        tuple(json.loads(agents)), tuple(tuple(w) for w in json.loads(done)), reason,  # type: ignore[misc]
    )
