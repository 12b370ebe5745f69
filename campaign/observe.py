"""What the runner knows about a run at any moment, and the invariants checked against it.

The conditions of the timeline are evaluated against it in conditions.py.

Three sources, chosen so that every check still works while one process is down:
- the GCS's own status document (`GcsClient.status()`, the same as `acw status --json`):
  queues, task states, connections, battery-enough flags, BT status;
- the processes' files: the GCS's JSON-lines journal (its named events) and every
  process's console log (the thesis's readable lines, e.g. `[Recharge] Charging...`, from
  which the active tree branch of each companion is read);
- vehicle telemetry from a passive listener on an extra stub output (telemetry.py).

The journals also feed the report's own records: the inspection images (images.py, with the
invariant no_image_repeated), the companions' charging and the stub's pad occupancy.
"""

from __future__ import annotations

import math
import re
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from acw.geometry import Vec3, horizontal_distance
from acw.status import BtStatus, StatusDocument
from campaign.images import ImageLedger
from campaign.model import Invariants, Scenario
from campaign.telemetry import Telemetry

# Which branch of the tree a node named in a console line belongs to.
NODE_BRANCH = {
    "Recharge": "Recharge", "GoNearChargingPad": "Recharge", "IsBatteryFull": "Recharge",
    "BackToStation": "BackToStation",
    "GoNearWP": "Inspect", "TakeImage": "Inspect",
    "MonitorHumanTarget": "Monitor",
    "GoNearStation": "DeliverTool", "GoNearToolStation": "DeliverTool", "PickTool": "DeliverTool",
    "DeliverTool": "DeliverTool",
    "DropTool": "DropTool",
    "checkBeaconTimeout": "Emergency",
}
# Nodes shared by several task trees: the branch is the type of the agent's current task.
SHARED_NODES = {"GoNearHumanTarget", "GoNearHuman"}
TYPE_BRANCH = {"inspect": "Inspect", "monitor": "Monitor", "deliver": "DeliverTool", "recharge": "Recharge"}
_LINE = re.compile(r"\[(?P<node>[A-Za-z_]+)\]\s*(?P<text>.*)$")


@dataclass
class ObservedAgent:
    """One companion as the runner sees it: the GCS's view, its console and its journal."""

    id: str
    connected: bool = False
    battery_enough: bool | None = None
    queue: list[str] = field(default_factory=list)
    branch: str = ""  # from the companion's console
    node: str = ""
    bt: BtStatus | None = None  # the companion's last BT status, as the GCS relays it
    lines: list[tuple[float, str]] = field(default_factory=list)
    permission_waiting: str = ""
    current: str = ""  # from the companion's journal: task_started .. task_result
    current_type: str = ""
    journal_seen: bool = False


@dataclass
class ObservedTask:
    """One task as the GCS's last status document lists it."""

    id: str
    type: str = ""
    state: str = ""
    agents: list[str] = field(default_factory=list)
    reason: str = ""
    waypoints_total: int = 0  # an inspection's progress, as the GCS counts it
    waypoints_done: int = 0


@dataclass
class Violation:
    t: float
    invariant: str
    detail: str


@dataclass
class Interval:
    """One stretch of an agent executing a task, for the Gantt chart."""

    agent: str
    task: str
    type: str
    start: float
    end: float | None = None
    outcome: str = ""


@dataclass
class PadStay:
    """One vehicle standing on one charging pad, for the pad occupancy chart: from its landing
    there (the stub's journal `landed` with `pad`; the run's start for a vehicle starting on
    it) to its next take-off (None: still there)."""

    vehicle: str
    pad: str
    start: float
    end: float | None = None


class Observation:
    def __init__(self, scenario: Scenario, telemetry: Telemetry) -> None:
        self.scenario = scenario
        self.telemetry = telemetry
        self.agents: dict[str, ObservedAgent] = {a: ObservedAgent(a) for a in scenario.agents}
        self.tasks: dict[str, ObservedTask] = {}
        self.gcs_up = False
        self.gcs_status: dict[str, Any] = {}
        self.gcs_events: list[dict[str, Any]] = []
        self.gcs_lines: list[tuple[float, str]] = []
        self.acked: dict[str, float] = {}  # task id -> sim time the GCS acknowledged it
        self.cancelled: set[str] = set()  # acknowledged as cancelled or replaced
        self.final_seen: set[str] = set()
        self.violations: list[Violation] = []
        self.intervals: list[Interval] = []
        self.events: list[tuple[float, str, str]] = []  # (t, who, what) marked on the plots
        self._open: dict[str, Interval] = {}
        self._separation_reported: set[tuple[str, ...]] = set()
        self._dead_reported: set[str] = set()
        self.min_separation_seen: float = math.inf
        self.gcs_restarted_at: float | None = None
        # Where each human is, as the runner knows it: the world file's place, then every
        # move_human the GCS acknowledged; for a human no step moved, the GCS's status
        # document (someone else moved them). min_human_distance is checked against these.
        self.humans: dict[str, Vec3] = dict(scenario.world.humans)
        self._moved_humans: set[str] = set()
        # Deliveries: task id -> the human it hands a tool to (each add_task the GCS
        # acknowledged, then the GCS's own list), so the delivering vehicle is told apart.
        self.deliveries: dict[str, str] = {}
        self.min_human_distance_seen: float = math.inf
        self.closest_human: dict[str, Any] | None = None  # where the closest approach happened
        self._human_reported: set[tuple[str, str]] = set()
        self._handing_over: dict[tuple[str, str], float] = {}  # (vehicle, human) -> exempt until (sim s)
        # The chaos section's progress (set by the runner; done at once without one).
        self.chaos_done: bool = scenario.chaos is None
        self.chaos_progress: str = "no chaos section" if scenario.chaos is None else "chaos not started"
        # Inspection images (companions' pictures, the GCS's reports of them), companions'
        # charging (t, agent, pad) and who stands on which pad (the stub's landings).
        self.images = ImageLedger()
        self.charging: list[tuple[float, str, str]] = []
        self.pad_stays: list[PadStay] = []
        self._on_pad: dict[str, PadStay] = {}
        radius = scenario.planner.thresholds.pad_radius
        for v in scenario.fleet.vehicles:
            pad = next((n for n, p in scenario.world.charging_pads.items() if horizontal_distance(v.start, p) <= radius), None)
            if pad is not None:
                self._on_pad[v.id] = PadStay(v.id, pad, 0.0)
                self.pad_stays.append(self._on_pad[v.id])
        # A journal record's own moment on this timeline: read a little after it was written
        # (the files are followed a few times per wall second), so its wall stamp says how
        # much earlier. The runner sets the speedup; None: the time it was read.
        self.speedup: float | None = None
        self.wall_clock: Callable[[], float] = time.time

    # ------------------------------------------------------------------ updates
    def on_status(self, t: float, st: dict[str, Any], asked: float | None = None) -> None:
        """A status document received at `t`, asked for at `asked` (default `t`).

        Read through the shared schema (acw.status); a document it refuses raises
        StatusError and changes nothing here."""
        doc = StatusDocument.from_dict(st)
        self.gcs_up = True
        self.gcs_status = st  # as received, for the post-mortem file
        for a in doc.agents:
            v = self.agents.get(a.id)
            if v is None:
                continue
            v.connected = a.connected
            v.battery_enough = a.battery_enough
            v.queue = list(a.queue)
            v.bt = a.bt
            v.permission_waiting = a.permission_waiting
        for hid, pos in doc.humans.items():
            if hid not in self._moved_humans:
                self.humans[hid] = pos
        seen = set()
        for d in doc.tasks:
            if d.type.value == "deliver" and isinstance(d.params.get("human"), str):
                self.deliveries[d.id] = d.params["human"]
            elif d.id in self.deliveries:  # an id reused with another type (Code 5.5)
                del self.deliveries[d.id]
            tv = self.tasks.setdefault(d.id, ObservedTask(d.id))
            tv.type, tv.state = d.type.value, d.state.value
            tv.agents, tv.reason = list(d.agents), d.reason
            tv.waypoints_total, tv.waypoints_done = d.waypoints_total, d.waypoints_done
            seen.add(tv.id)
            if tv.state in ("succeeded", "failed", "cancelled"):
                self.final_seen.add(tv.id)
        for tid in list(self.tasks):
            if tid not in seen:
                self.tasks[tid].state = "absent"
        self._gantt(t)
        # min: a request sent before the timeline's zero was set reads as a later time.
        self._check_lost(t, seen, t if asked is None else min(asked, t))

    def on_gcs_down(self) -> None:
        self.gcs_up = False

    def record_time(self, t: float, rec: dict[str, Any]) -> float:
        """When a journal record read at `t` was written, on this timeline (its wall stamp)."""
        wall = rec.get("wall")
        if self.speedup is None or not isinstance(wall, (int, float)):
            return t
        return t - max(0.0, self.wall_clock() - wall) * self.speedup

    def on_gcs_event(self, t: float, rec: dict[str, Any]) -> None:
        self.gcs_events.append(rec)
        name = rec.get("event", "")
        if name in ("image", "task_received", "task_succeeded"):
            self.images.gcs_record(self.record_time(t, rec), rec)
        if name in ("agent_connected", "agent_lost", "battery_enough", "task_succeeded", "task_failed",
                    "mission_over", "gcs_started", "permission_granted"):
            who = rec.get("id") or rec.get("agent") or "gcs"
            self.events.append((t, str(who), name))

    def on_gcs_line(self, t: float, line: str) -> None:
        self.gcs_lines.append((t, line))

    def on_agent_line(self, t: float, agent: str, line: str) -> None:
        v = self.agents.get(agent)
        if v is None:
            return
        v.lines.append((t, line))
        m = _LINE.search(line.split("]:", 1)[-1] if "]:" in line else line)
        if not m:
            return
        node, text = m.group("node"), m.group("text")
        if "halt requested" in text or "FINISHED" in text:
            return
        if node == "isBatteryEnough" and "false" in text:
            self.events.append((t, agent, "battery_enough=false"))
        if node in SHARED_NODES:
            first = v.queue[0] if v.queue else ""
            branch = TYPE_BRANCH.get(self.tasks[first].type, "") if first in self.tasks else ""
        else:
            branch = NODE_BRANCH.get(node, "")
        if branch:
            v.node, v.branch = node, branch
            if branch == "BackToStation":
                self.events.append((t, agent, "back_to_station"))

    def on_agent_event(self, t: float, agent: str, rec: dict[str, Any]) -> None:
        """The companion's journal (onboard/log.py): which task its tree is executing."""
        v = self.agents.get(agent)
        if v is None:
            return
        name = rec.get("event", "")
        if name == "console":
            return
        v.journal_seen = True
        if name == "task_started":
            self._end_interval(agent, t)
            v.current, v.current_type = str(rec.get("task", "")), str(rec.get("type", ""))
            iv = Interval(agent, v.current, v.current_type, t)
            self.intervals.append(iv)
            self._open[agent] = iv
        elif name == "task_result":
            if rec.get("task") == v.current:
                v.current = ""
                self._end_interval(agent, t, str(rec.get("outcome", "")))
        elif name in ("queue_emptied", "stop", "mission_over"):
            v.current = ""
            self._end_interval(agent, t)
        elif name == "battery_enough":
            self.events.append((t, agent, f"battery_enough={str(rec.get('enough')).lower()}"))
        elif name == "planner_lost":
            self.events.append((t, agent, "planner lost"))
        elif name == "image":
            self.images.picture(self.record_time(t, rec), agent, rec)
        elif name == "charging":
            self.charging.append((self.record_time(t, rec), agent, str(rec.get("pad", ""))))

    def on_stub_event(self, t: float, rec: dict[str, Any]) -> None:
        """The stub's journal: landings on a pad and take-offs, for the pad occupancy chart."""
        name, vid = rec.get("event", ""), str(rec.get("vehicle", ""))
        if name not in ("landed", "takeoff") or not vid:
            return
        at = self.record_time(t, rec)
        stay = self._on_pad.pop(vid, None)
        if stay is not None:  # a take-off, or a landing the take-off of was not journaled
            stay.end = at
        pad = rec.get("pad")
        if name == "landed" and isinstance(pad, str) and pad:
            self._on_pad[vid] = PadStay(vid, pad, at)
            self.pad_stays.append(self._on_pad[vid])

    def agent_gone(self, t: float, agent: str) -> None:
        """The companion process died: it executes nothing any more."""
        v = self.agents[agent]
        v.current, v.branch, v.node = "", "", ""
        self._end_interval(agent, t, "killed")

    def _end_interval(self, agent: str, t: float, outcome: str = "") -> None:
        iv = self._open.pop(agent, None)
        if iv is not None:
            iv.end = t
            iv.outcome = outcome

    def shift(self, dt: float) -> None:
        """Re-date everything recorded so far by -dt (the timeline's 0 is set after start-up)."""
        tel = self.telemetry
        for smp in tel.samples:
            smp.t = round(smp.t - dt, 2)
        for st in tel.states.values():
            st.last_seen -= dt
        tel._last_sample = {k: v - dt for k, v in tel._last_sample.items()}
        self.events = [(t - dt, who, what) for t, who, what in self.events]
        self.gcs_lines = [(t - dt, line) for t, line in self.gcs_lines]
        for v in self.agents.values():
            v.lines = [(t - dt, line) for t, line in v.lines]
        for iv in self.intervals:
            iv.start -= dt
            if iv.end is not None:
                iv.end -= dt
        for viol in self.violations:
            viol.t = round(viol.t - dt, 2)
        self.acked = {k: t - dt for k, t in self.acked.items()}
        if self.closest_human is not None:
            self.closest_human["t"] = round(self.closest_human["t"] - dt, 2)
        self._handing_over = {k: until - dt for k, until in self._handing_over.items()}
        self.images.shift(dt)
        self.charging = [(t - dt, who, pad) for t, who, pad in self.charging]
        for stay in self.pad_stays:
            # A vehicle standing on a pad from the start stands there from the timeline's 0
            # (start-up, minutes at a high speedup, would only stretch the chart).
            stay.start = max(0.0, stay.start - dt)
            if stay.end is not None:
                stay.end -= dt

    def note(self, t: float, who: str, what: str) -> None:
        self.events.append((t, who, what))

    def task_added(self, task: dict[str, Any]) -> None:
        """A task the GCS acknowledged (add_task, change_task): remember whom a delivery serves."""
        if task.get("type") == "deliver":
            self.deliveries[str(task["id"])] = str(task["human"])
        else:  # an id reused with another type replaces the delivery (Code 5.5)
            self.deliveries.pop(str(task.get("id")), None)

    def human_moved(self, t: float, human: str, to: Vec3 | list[float]) -> None:
        """A move_human the GCS acknowledged: the human is there from now on."""
        self.humans[human] = (float(to[0]), float(to[1]), float(to[2]))
        self._moved_humans.add(human)

    # ------------------------------------------------------------------ Gantt
    def executing(self, agent: str) -> str:
        """The task the agent's tree is executing (its journal), else the GCS's view of it."""
        v = self.agents[agent]
        if v.journal_seen:
            return v.current
        if not v.connected or not v.queue:
            return ""
        first = v.queue[0]
        tv = self.tasks.get(first)
        if tv is None:
            return ""
        if tv.state == "running":
            return first
        if v.branch and TYPE_BRANCH.get(tv.type) == v.branch:
            return first
        return ""

    def _gantt(self, t: float) -> None:
        """Fallback Gantt from the GCS's view, for companions that keep no journal."""
        for a in self.agents:
            if self.agents[a].journal_seen:
                continue
            cur = self.executing(a)
            iv = self._open.get(a)
            if iv is not None and iv.task != cur:
                iv.end = t
                del self._open[a]
                iv = None
            if cur and iv is None:
                iv = Interval(a, cur, self.tasks[cur].type if cur in self.tasks else "", t)
                self.intervals.append(iv)
                self._open[a] = iv

    def close(self, t: float) -> None:
        for iv in self._open.values():
            iv.end = t
        self._open.clear()
        for stay in self._on_pad.values():
            stay.end = t
        self._on_pad.clear()

    # ------------------------------------------------------------------ invariants
    def _check_lost(self, t: float, seen: set[str], asked: float) -> None:
        if not self.scenario.invariants.no_task_lost:
            return
        for tid, at in self.acked.items():
            if tid in seen or tid in self.cancelled or tid in self.final_seen:
                continue
            # Only a document asked for after the acknowledgement must list the task: a big
            # status (100 tasks, many parts) asked for before it can arrive after it (`stress`
            # on a loaded machine). Plus a moment for the GCS between storing and listing.
            if asked - at < 2.0:
                continue
            self.violate(t, "no_task_lost", f"{tid} was acknowledged at {at:.1f} s but the GCS no longer lists it")
            self.final_seen.add(tid)  # report once

    def check_images(self, t: float) -> None:
        """no_image_repeated: a picture taken of a waypoint the GCS had already recorded done
        (campaign/images.py says why a report the GCS journals `new: false` is not enough)."""
        for p in self.images.check():
            if not self.scenario.invariants.no_image_repeated:
                continue
            x, y, z = p.waypoint
            later = f"{p.after_done * self.speedup:.1f} s" if self.speedup else f"{p.after_done:.2f} s wall"
            self.violate(p.t, "no_image_repeated",
                         f"{p.agent} imaged waypoint ({x:g}, {y:g}, {z:g}) of {p.task} again, {later} after "
                         "the GCS had recorded it done")

    def check_vehicles(self, t: float) -> None:
        inv: Invariants = self.scenario.invariants
        states = self.telemetry.states
        if inv.no_empty_battery:
            for vid, s in states.items():
                if s.dead and vid not in self._dead_reported:
                    self._dead_reported.add(vid)
                    self.violate(t, "no_empty_battery", f"{vid} died of an empty battery at {s.position}")
        self.check_humans(t)
        if inv.min_separation is None and not inv.clearance:
            return
        world = self.scenario.world
        spots = list(world.charging_pads.values()) + list(world.parking_stations.values())
        airborne = []
        for vid, s in states.items():
            if s.position is None or s.on_ground:
                continue
            if any(horizontal_distance(s.position, p) <= inv.pad_radius for p in spots):
                continue
            airborne.append((vid, s.position))
        for i in range(len(airborne)):
            for j in range(i + 1, len(airborne)):
                (a, pa), (b, pb) = airborne[i], airborne[j]
                d = math.dist(pa, pb)
                self.min_separation_seen = min(self.min_separation_seen, d)
                key = (a, b)
                if inv.clearance:
                    self._check_clearance(t, a, pa, b, pb)
                if inv.min_separation is None:
                    continue
                if d < inv.min_separation:
                    if key not in self._separation_reported:
                        self._separation_reported.add(key)
                        self.violate(t, "min_separation", f"{a} and {b} {d:.2f} m apart at ({pa[0]:.1f}, {pa[1]:.1f}, {pa[2]:.1f})")
                elif d > inv.min_separation * 2:
                    self._separation_reported.discard(key)

    def _check_clearance(self, t: float, a: str, pa: Vec3, b: str, pb: Vec3) -> None:
        """The clearance invariant: closer than the companions' clearance across and up or down."""
        c = self.scenario.planner.flight.clearance
        key = (a, b, "clearance")
        if horizontal_distance(pa, pb) < c.horizontal and abs(pa[2] - pb[2]) < c.vertical:
            if key not in self._separation_reported:
                self._separation_reported.add(key)
                self.violate(t, "clearance", f"{a} and {b} {horizontal_distance(pa, pb):.2f} m apart across and "
                                             f"{abs(pa[2] - pb[2]):.2f} m up or down at ({pa[0]:.1f}, {pa[1]:.1f}, "
                                             f"{pa[2]:.1f}); clearance {c.horizontal:g} m / {c.vertical:g} m")
        elif horizontal_distance(pa, pb) > 2 * c.horizontal or abs(pa[2] - pb[2]) > 2 * c.vertical:
            self._separation_reported.discard(key)

    def delivering_to(self, vid: str) -> str:
        """The human the vehicle is delivering a tool to ("" if none): the delivery its
        companion's tree is executing (journal), or the first entry of the queue the GCS last
        sent it (the GCS's view, for the moments before the journal tells)."""
        v = self.agents.get(vid)
        if v is None:
            return ""
        for tid in ([v.current] if v.current else []) + v.queue[:1]:
            if tid in self.deliveries:
                return self.deliveries[tid]
        return ""

    def check_humans(self, t: float) -> None:
        """min_human_distance: no airborne vehicle within the limit of a human (3-D), except
        the one delivering a tool to that human — while it delivers, then until it has flown
        off the hand-over point (beyond the limit, and at least handover_grace seconds after
        the delivery). Exempt vehicles are not measured."""
        inv = self.scenario.invariants
        limit = inv.human_limit
        if limit is None:
            return
        for vid, s in self.telemetry.states.items():
            if s.position is None or s.on_ground:
                continue
            target = self.delivering_to(vid)
            for hid, hp in self.humans.items():
                key = (vid, hid)
                d = math.dist(s.position, hp)
                if hid == target:
                    self._handing_over[key] = t
                if key in self._handing_over:
                    # The deliverer is at the hand-over point until it has flown off it (the
                    # grace) — however long a fault keeps it there (its autopilot link cut,
                    # its companion dead): what matters is that it never comes back.
                    if d < limit or t <= self._handing_over[key] + inv.handover_grace:
                        continue
                    del self._handing_over[key]
                if d < self.min_human_distance_seen:
                    self.min_human_distance_seen = d
                    self.closest_human = {"distance": round(d, 3), "vehicle": vid, "human": hid, "t": round(t, 2),
                                          "position": [round(c, 2) for c in s.position],
                                          "human_position": [round(c, 2) for c in hp]}
                if d < limit:
                    if key not in self._human_reported:
                        self._human_reported.add(key)
                        x, y, z = s.position
                        self.violate(t, "min_human_distance",
                                     f"{vid} {d:.2f} m from {hid} at ({x:.1f}, {y:.1f}, {z:.1f}); "
                                     f"{hid} at ({hp[0]:.1f}, {hp[1]:.1f}, {hp[2]:.1f}); limit {limit:.2f} m"
                                     + (f" ({vid} delivering to {target})" if target else ""))
                elif d > limit * 2:
                    self._human_reported.discard(key)

    def violate(self, t: float, invariant: str, detail: str) -> None:
        self.violations.append(Violation(round(t, 2), invariant, detail))
        self.events.append((t, "invariant", invariant))
