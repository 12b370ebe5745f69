"""Inspection images as a run records them, and the invariant no_image_repeated.

Two sources, both journals the runner follows:

- a companion's `image` record (onboard TakeImage, written just before it sends
  ACW_IMAGE_TAKEN): one **picture**, really taken, with the waypoint and the wall time;
- the GCS's `image` record (GcsService.on_image): one **report** of a picture that reached
  it, with the task's own waypoint, `new` (false: the GCS had that waypoint done already)
  and the inspection's progress (`done`, `remaining`).

A report is not a picture. The link layer drops a retry of one ACW_IMAGE_TAKEN within one
GCS life (acw/link/reliable.py: the same ack_seq is a duplicate), but the same picture does
reach the GCS again — journaled `new: false` — when its retry crosses a GCS restart (the new
GCS has a fresh duplicate filter) or when the companion sends it again after its link gave
up (`again_when_heard`: a new ack_seq). Those are retransmissions, not re-takes. So the
invariant judges pictures: a picture is a **re-take** when it was taken (companion journal,
wall clock) after the GCS had recorded that waypoint done — its first `image` record of it
with `new: true`, or its `task_succeeded` of the task. The retransmitted picture was taken
before its own first report, so it never counts, however often it is reported again.

Pure bookkeeping, fed record by record; the Observation calls it and raises the violations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from acw.geometry import Vec3

# A picture's waypoint (the queue's, float32 on the wire) is matched to the GCS's (the task's
# own) within this distance: far below the spacing of any two waypoints of one inspection.
MATCH = 0.005


@dataclass
class Picture:
    """One image a companion took (its journal's `image` record)."""

    agent: str
    task: str
    waypoint: Vec3
    wall: float  # Unix seconds, comparable across processes
    t: float  # sim seconds of the run's timeline
    retake: bool = False
    after_done: float = 0.0  # a re-take: wall seconds after the GCS had recorded its waypoint done


@dataclass
class ImageReport:
    """One GCS `image` record: a picture that reached the GCS, and the progress it left."""

    t: float
    agent: str
    task: str
    waypoint: Vec3
    new: bool
    done: int
    remaining: int

    @property
    def total(self) -> int:
        return self.done + self.remaining


@dataclass
class _TaskDone:
    """What the GCS recorded done of one task id (since it was last added as a new task)."""

    waypoints: list[tuple[Vec3, float]] = field(default_factory=list)  # waypoint, wall of its first new report
    finished: float | None = None  # wall of its task_succeeded
    # Waypoints reported `new: false` with no `new: true` report of them in the journal (done by
    # an inspector's result): their done time is their first picture's, found when checked.
    unexplained: list[Vec3] = field(default_factory=list)


def _vec(v: Any) -> Vec3 | None:
    if not isinstance(v, (list, tuple)) or len(v) != 3:
        return None
    try:
        x, y, z = (float(c) for c in v)
    except (TypeError, ValueError):
        return None
    return (x, y, z) if all(math.isfinite(c) for c in (x, y, z)) else None


def _near(a: Vec3, b: Vec3) -> bool:
    return math.dist(a, b) <= MATCH


class ImageLedger:
    """Pictures and reports of a run; finds the re-takes (`check`)."""

    def __init__(self) -> None:
        self.pictures: list[Picture] = []
        self.reports: list[ImageReport] = []
        self._done: dict[str, _TaskDone] = {}
        self._dirty = False

    # ------------------------------------------------------------------ feeding
    def gcs_record(self, t: float, rec: dict[str, Any]) -> None:
        """One record of the GCS journal (only the ones about tasks and images matter)."""
        name = rec.get("event")
        wall = rec.get("wall")
        if name == "task_received":
            task = rec.get("task")
            if isinstance(task, dict) and rec.get("result") != "updated" and task.get("id"):
                # A new task under this id (new, reused after it finished, or another type):
                # what was done of the old one is not done of this one. An update keeps it.
                self._done.pop(str(task["id"]), None)
            return
        if name == "task_succeeded" and isinstance(wall, (int, float)) and not rec.get("planned"):
            done = self._done.setdefault(str(rec.get("id", "")), _TaskDone())
            if done.finished is None:
                done.finished = float(wall)
                self._dirty = True
            return
        if name != "image":
            return
        wp = _vec(rec.get("waypoint"))
        if wp is None or not isinstance(wall, (int, float)):
            return
        task = str(rec.get("task", ""))
        new = bool(rec.get("new"))
        self.reports.append(ImageReport(t, str(rec.get("agent", "")), task, wp, new,
                                        int(rec.get("done", 0) or 0), int(rec.get("remaining", 0) or 0)))
        done = self._done.setdefault(task, _TaskDone())
        known = any(_near(w, wp) for w, _ in done.waypoints)
        if new and not known:
            done.waypoints.append((wp, float(wall)))
            self._dirty = True
        elif not new and not known and not any(_near(w, wp) for w in done.unexplained):
            done.unexplained.append(wp)
            self._dirty = True

    def picture(self, t: float, agent: str, rec: dict[str, Any]) -> None:
        """A companion journal's `image` record."""
        wp, wall = _vec(rec.get("waypoint")), rec.get("wall")
        if wp is None or not isinstance(wall, (int, float)):
            return
        self.pictures.append(Picture(agent, str(rec.get("task", "")), wp, float(wall), t))
        self._dirty = True

    def shift(self, dt: float) -> None:
        for p in self.pictures:
            p.t -= dt
        for r in self.reports:
            r.t -= dt

    # ------------------------------------------------------------------ the invariant
    def done_since(self, task: str, wp: Vec3) -> float | None:
        """Since when (wall) the GCS has had that waypoint of the task done, as far as its
        journal tells (None: not done, or not known to be)."""
        done = self._done.get(task)
        if done is None:
            return None
        times = [w for p, w in done.waypoints if _near(p, wp)]
        if any(_near(p, wp) for p in done.unexplained):
            # Done by its inspector's result, whose share it was: the first picture of it.
            taken = [p.wall for p in self.pictures if p.task == task and _near(p.waypoint, wp)]
            if taken:
                times.append(min(taken))
        if done.finished is not None:
            times.append(done.finished)
        return min(times) if times else None

    def check(self) -> list[Picture]:
        """The pictures newly found to be re-takes (each found once)."""
        if not self._dirty:
            return []
        self._dirty = False
        found = []
        for p in self.pictures:
            if p.retake:
                continue
            since = self.done_since(p.task, p.waypoint)
            if since is not None and p.wall > since:
                p.retake, p.after_done = True, p.wall - since
                found.append(p)
        return found

    # ------------------------------------------------------------------ for the report
    def progress(self) -> dict[str, list[ImageReport]]:
        """Per inspection, its reports in order (the cumulative count is each one's `done`)."""
        out: dict[str, list[ImageReport]] = {}
        for r in self.reports:
            out.setdefault(r.task, []).append(r)
        return out

    def summary(self) -> dict[str, dict[str, Any]]:
        """Per task: pictures taken, reports received (new and again), re-takes, last progress."""
        out: dict[str, dict[str, Any]] = {}
        for task, reps in self.progress().items():
            last = reps[-1]
            out[task] = {"waypoints_total": last.total, "waypoints_done": max(r.done for r in reps),
                         "reports": len(reps), "reported_again": sum(1 for r in reps if not r.new)}
        for p in self.pictures:
            s = out.setdefault(p.task, {"waypoints_total": None, "waypoints_done": 0, "reports": 0, "reported_again": 0})
            s["pictures"] = s.get("pictures", 0) + 1
            s["retakes"] = s.get("retakes", 0) + int(p.retake)
        for s in out.values():
            s.setdefault("pictures", 0)
            s.setdefault("retakes", 0)
        return out
