"""The companion's blackboard: what the link callbacks write and the BT nodes read.

Thesis §4.3.1: "the only task of the callback functions ... is to update the value of the
corresponding internal variables" — the queue, flags, human poses, permissions. The nodes
decide; this object only holds state and the few operations that must be done the same way
wherever they are triggered (finishing a task, emptying the queue).
"""

from __future__ import annotations

import asyncio
import math
from dataclasses import dataclass, field

from acw.config import PlannerConfig
from acw.energy import FULL_LEVEL, nearest_pad
from acw.formations import slot_position
from acw.geometry import Vec3, horizontal_distance
from acw.separation import MoveState, Traffic
from acw.simclock import SimClock
from acw.tasks import AcwType, Assignment, TaskOutcome, TaskType
from acw.world import World
from onboard.log import AgentLog
from onboard.picture import TrafficPicture
from onboard.ports import AutopilotPort, NullUplink, Uplink

# Horizontal distance of the tool hand-over point from the human (Physical-ACW, §3.1.3).
HANDOVER_DISTANCE = 1.0
# Tools are picked and dropped hovering this high above their station.
STATION_HOVER = 1.0
# A task whose flights fail this many times in a row is reported failed and dropped.
MAX_FLIGHT_FAILURES = 3
# Sim seconds between a failed flight and the next attempt (no command storm on a refusing vehicle).
FLIGHT_RETRY_DELAY = 5.0
# Touch-downs off the pad's charging area before Recharge gives up (a BT failure, no more climbs back).
MAX_PAD_LANDINGS = 3
# How far (m) beyond the pad's charging area a grounded position estimate may drift while the
# vehicle stands on the pad (PX4 SIH: 0.7 → 1.1 m in 5 s).
LANDED_DRIFT = 1.0
# Relayed traffic older than this (sim seconds) is not trusted: the GCS sends it every second.
TRAFFIC_STALE = 3.0


@dataclass
class AgentContext:
    agent_id: str
    acw_type: AcwType
    world: World
    planner: PlannerConfig
    clock: SimClock
    autopilot: AutopilotPort
    log: AgentLog
    uplink: Uplink = field(default_factory=NullUplink)
    home_pad: str = ""  # the pad this agent recharges on (its start pad, else the nearest)
    parking: str = ""  # the parking station of BackToStation
    transit_altitude: float | None = None  # this vehicle's flight layer (None: straight lines)
    sysid: int = 0  # the vehicle's MAVLink system id (right of way between equal priorities)
    queue: list[Assignment] = field(default_factory=list)
    queue_version: int = 0
    battery_enough: bool = True
    mission_over: bool = False
    held_tool: str = ""
    gcs_connected: bool = False
    last_planner_beacon: float | None = None
    humans: dict[str, Vec3] = field(default_factory=dict)
    permissions: dict[str, bool] = field(default_factory=dict)
    visited: dict[tuple[str, str], list[Vec3]] = field(default_factory=dict)  # (task id, type) → waypoints done
    images: list[dict] = field(default_factory=list)
    failsafe_reported: str = ""
    planner_was_lost: bool = False
    flight_retry_at: float = 0.0  # sim time before which no new flight is tried (after a failure)
    # Separation (acw.separation): the other vehicles as the GCS last relayed them, and this
    # vehicle's own announced set-point (ACW_INTENT): where, in which move state, which seq.
    picture: TrafficPicture = field(default_factory=TrafficPicture)
    setpoint: Vec3 | None = None
    move_state: MoveState = MoveState.MOVING
    intent_seq: int = 0
    # Landing on a pad (Recharge): the pad whose landing is under way (its nearness is judged
    # where the vehicle touches down, not during the descent), and the pad given up after
    # MAX_PAD_LANDINGS touch-downs off it (no more climbs back until a new queue or another pad).
    pad_landing: str = ""
    pad_given_up: str = ""
    # The pad a touch-down was judged on, until the vehicle takes off again: a real autopilot's
    # position estimate keeps drifting on the ground (PX4 SIH: 0.7 → 1.1 m off in 5 s), while
    # the vehicle itself does not move.
    landed_on_pad: str = ""
    # Shared pads (onboard.pads, docs/companion.md "Pads"): the pad this companion chose itself
    # in a battery emergency because the one it was to use is taken (charging_pad follows it
    # until the vehicle takes off with the emergency over, or the planner names another pad),
    # the pad found taken that led to it, the pad it holds beside waiting for it to be free,
    # and the pad it waits for landed at its parking station (none free).
    pad_choice: str = ""
    pad_refused: str = ""
    pad_hold: str = ""  # the pad chosen is taken, but the only one it reaches: it holds beside it
    waiting_for_pad: str = ""
    parked_for_pad: str = ""
    _started: tuple[str, str] | None = None  # (id, type) of the head task once a node worked on it
    _flight_failures: int = 0
    _background: set = field(default_factory=set)

    def __post_init__(self) -> None:
        if not self.humans:
            self.humans = dict(self.world.humans)
        if not self.home_pad or self.home_pad not in self.world.charging_pads:
            self.home_pad = next(iter(self.world.charging_pads))
        if not self.parking or self.parking not in self.world.parking_stations:
            self.parking = next(iter(self.world.parking_stations))

    # -- reading -------------------------------------------------------------------

    def head(self) -> Assignment | None:
        """The first task of the queue: the one to perform now (Fig. 4.4)."""
        return self.queue[0] if self.queue else None

    def head_is(self, ttype: TaskType) -> bool:
        h = self.head()
        return h is not None and h.type is ttype

    @property
    def position(self) -> Vec3 | None:
        return self.autopilot.position

    @property
    def battery(self) -> float | None:
        return self.autopilot.battery

    def state_name(self) -> str:
        """The beacon's agent state (ACW_AGENT_STATE)."""
        if self.mission_over:
            return "mission_over"
        if not self.battery_enough or (self.last_planner_beacon is not None and not self.gcs_connected):
            return "emergency"
        if self.queue and self.queue[0].type is not TaskType.RECHARGE:
            return "working"
        return "idle" if self.resting() else "recharging"

    def resting(self) -> bool:
        """Idle time needs nothing more (IsBatteryFull): full and on the ground. With pads
        shared in time (planner config `shared_pads`) an idle vehicle never takes a pad for
        itself — only a planner Recharge, booked, or an emergency lands on one — so on the
        ground off every pad it rests whatever its charge (the planner adds a recharge before
        its next task if it needs one); on a pad it charges to full, then leaves it
        (`leaves_pad`)."""
        if self.autopilot.in_air:
            return False
        if self.idle_on_shared_pads():
            return not self.pad_under()
        b = self.battery
        return b is not None and b >= FULL_LEVEL

    def idle_on_shared_pads(self) -> bool:
        """Idle time (battery enough, no Recharge at the head) with the pads shared in time,
        the vehicle's station within reach (`far_from_home`)."""
        return bool(self.planner.shared_pads) and self.battery_enough and not self.head_is(TaskType.RECHARGE) \
            and not self.pad_choice and not self.far_from_home()

    def far_from_home(self) -> bool:
        """With the pads shared: not full, and the flight to its parking station would leave
        less than the reserve. Such a vehicle is idle as with pads of its own — it tops up on
        a pad (the one nearest to it, `idle_pad`), landing nearby while that is taken — and
        then flies home. Why: along a line the stations are at the vehicles' own pads, and an
        idle drone may be far from its own (seen: one at 36 %, 350 m from its station, landed
        beside a pad to rest and was still there when the mission ended)."""
        pos, b = self.position, self.battery
        if not self.planner.shared_pads or pos is None or b is None or b >= FULL_LEVEL:
            return False
        station = self.parking_station()[1]
        return b - self.planner.energy.flight(pos, station)[0] < self.planner.energy.reserve

    def leaves_pad(self) -> bool:
        """Idle on a shared pad and charged full: the pad is for the vehicles the planner books
        on it, so this one goes to its parking station."""
        b = self.battery
        return self.idle_on_shared_pads() and b is not None and b >= FULL_LEVEL

    # -- places --------------------------------------------------------------------

    def next_waypoint(self) -> Vec3 | None:
        """Inspection: the first waypoint of this agent's subset not yet imaged (planned order)."""
        h = self.head()
        if h is None or h.type is not TaskType.INSPECT:
            return None
        done = self.visited.get((h.id, h.type.value), [])
        for w in h.waypoints or h.task.waypoints:
            if not any(math.dist(w, d) < 1e-6 for d in done):
                return w
        return None

    def others(self) -> list[Traffic]:
        """Other airborne vehicles as last relayed by the GCS, if recent (separation)."""
        return _traffic(self.picture.fresh(self.clock.now(), TRAFFIC_STALE))

    def last_known_others(self) -> list[Traffic]:
        """The last whole picture, however old: all there is to go by without a GCS."""
        return _traffic(self.picture.entries)

    def known_others(self) -> list[Traffic]:
        """The picture to decide by: the recent one while the GCS is heard, else the last
        whole one, however old (as `onboard.flight.clear_to_fly` judges without a GCS)."""
        return self.others() if self.gcs_connected else self.last_known_others()

    @property
    def holding(self) -> bool:
        return self.move_state is MoveState.HOLDING

    def right_of_way_priority(self) -> int:
        """This vehicle's right of way: the priority of the task it performs (0: none)."""
        h = self.head()
        return h.type.priority if h is not None else 0

    def human_position(self, human: str) -> Vec3:
        return self.humans.get(human) or self.world.humans[human]

    def human_target(self) -> Vec3 | None:
        """Where GoNearHuman flies: the formation slot (monitor) or the hand-over point (deliver)."""
        h = self.head()
        if h is None or h.type not in (TaskType.MONITOR, TaskType.DELIVER):
            return None
        human = self.human_position(h.task.human)
        if h.type is TaskType.MONITOR:
            count = max(1, len(h.agents) or h.task.number)
            slot = slot_position(human, h.formation or "line", count, h.slot, h.task.distance)
            if self.transit_altitude is not None:
                # Each drone of a formation holds its slot at its own flight layer: entering,
                # re-slotting and following are then level moves a layer apart, never vertical
                # moves through a neighbour's height.
                slot = (slot[0], slot[1], self.transit_altitude)
            return slot
        # Deliver: HANDOVER_DISTANCE metres from the human, on the side the drone comes from;
        # with flight layers on a bearing of its own (layer k of n: k/n of a turn), so two
        # drones delivering to one human never share the hand-over point.
        pos = self.position or human
        dx, dy = pos[0] - human[0], pos[1] - human[1]
        f = self.planner.flight
        if self.transit_altitude is not None and f.spacing > 0:
            k = round((self.transit_altitude - f.base) / f.spacing)
            dx, dy = math.cos(2 * math.pi * k / f.count), math.sin(2 * math.pi * k / f.count)
        norm = math.hypot(dx, dy)
        if norm < 1e-3:
            dx, dy, norm = 1.0, 0.0, 1.0
        return (human[0] + HANDOVER_DISTANCE * dx / norm, human[1] + HANDOVER_DISTANCE * dy / norm, human[2])

    def near_human_radius(self) -> float:
        """IsNearHuman: within the monitoring distance (or hand-over distance) + 1 m (docs/design.md §5)."""
        h = self.head()
        base = h.task.distance if h is not None and h.type is TaskType.MONITOR else HANDOVER_DISTANCE
        return base + self.planner.thresholds.near_human_extra

    def is_near_human(self) -> bool:
        h = self.head()
        pos = self.position
        if h is None or pos is None or h.type not in (TaskType.MONITOR, TaskType.DELIVER):
            return False
        if not self.autopilot.in_air:
            return False
        return horizontal_distance(pos, self.human_position(h.task.human)) <= self.near_human_radius()

    def needs_tool_drop(self) -> bool:
        """A held tool that the current task does not need goes back first (docs/design.md §5)."""
        if not self.held_tool:
            return False
        h = self.head()
        return not (h is not None and h.type is TaskType.DELIVER and h.task.tool == self.held_tool)

    def tool_station_point(self) -> Vec3 | None:
        """The hover point over the station of the tool to drop, else of the tool to pick."""
        tool = ""
        if self.needs_tool_drop():
            tool = self.held_tool
        elif self.head_is(TaskType.DELIVER):
            tool = self.head().task.tool  # type: ignore[union-attr]
        if not tool or tool not in self.world.tools:
            return None
        s = self.world.tool_position(tool)
        # With flight layers the tool is handled at the vehicle's own layer over the station,
        # so two vehicles at the shared station are a layer apart, never at one point.
        z = s[2] + STATION_HOVER if self.transit_altitude is None else max(s[2] + STATION_HOVER, self.transit_altitude)
        return (s[0], s[1], z)

    def charging_pad(self) -> tuple[str, Vec3]:
        """The pad this companion chose in a battery emergency (its pad was taken), else the
        planner's pad for a Recharge task, else `idle_pad`: the pad it stands on, or its own."""
        pads = self.world.charging_pads
        if self.pad_choice in pads:
            return self.pad_choice, pads[self.pad_choice]
        h = self.head()
        if h is not None and h.type is TaskType.RECHARGE and h.task.pad in pads:
            return h.task.pad, pads[h.task.pad]
        idle = self.idle_pad()
        return idle, pads[idle]

    def off_pad(self, pad: Vec3) -> float | None:
        """How far (horizontally, m) the vehicle is from `pad`; None without a position."""
        pos = self.position
        return None if pos is None else horizontal_distance(pos, pad)

    def vehicle_failsafe(self) -> str:
        """Why the vehicle's own failsafe owns it ("" if not): the autopilot's failsafe mode, or
        what the emergency protocol found (critical or empty battery, a lost autopilot). While
        it is set no node commands anything — running coroutines included."""
        return self.autopilot.failsafe or self.failsafe_reported

    def parking_station(self) -> tuple[str, Vec3]:
        return self.parking, self.world.parking_stations[self.parking]

    def free_pads(self) -> list[str]:
        """Pads the energy check may count on (the nearer counts): the pad of the next Recharge
        in the queue — the planner books it for this vehicle, on pads other vehicles use at
        other times — and the pad it charges on when idle (`idle_pad`); no other, any other may
        be taken. The planner budgets the same two (docs/planner.md, "Recharges"). With pads
        shared in time, every pad (the nearest counts). In an emergency, while it flies
        there, the pad it chose."""
        pads = self.world.charging_pads
        if self.pad_choice in pads:
            return [self.pad_choice]
        out = [e.task.pad for e in self.queue if e.type is TaskType.RECHARGE and e.task.pad in pads][:1]
        if self.planner.shared_pads:
            # Pads shared in time: no pad is this vehicle's own; the planner books one for
            # each recharge and, past the last, counts the nearest pad (gcs.planner.sim
            # companion_checks) — a taken one is the emergency protocol's (onboard.pads).
            return out + [p for p in pads if p not in out]
        return out + [p for p in (self.idle_pad(),) if p not in out]

    def idle_pad(self) -> str:
        """Where the vehicle charges with nothing to do: the pad it stands on (a planner
        Recharge with nothing after it leaves it there, and the planner books the pad to it),
        else its own pad — or, far from home with the pads shared, the pad nearest to it."""
        under = self.pad_under()
        if under:
            return under
        if self.far_from_home() and self.position is not None:
            found = nearest_pad(self.world, self.position)
            if found is not None:
                return found[0]
        return self.home_pad

    def standing_on(self) -> str:
        """The pad a touch-down was judged on (`landed_on_pad`) while the vehicle is still on
        the ground there: within the pad's charging area plus LANDED_DRIFT of it, however its
        grounded estimate drifts ("" otherwise — a judgement left over from before a take-off
        the companion did not see through, a vehicle landed elsewhere since)."""
        pad = self.world.charging_pads.get(self.landed_on_pad)
        off = self.off_pad(pad) if pad is not None else None
        if off is None or self.autopilot.in_air or off > self.planner.thresholds.pad_radius + LANDED_DRIFT:
            return ""
        return self.landed_on_pad

    def pad_under(self) -> str:
        """The pad the vehicle stands on: the one a touch-down was judged on (`standing_on`),
        else — a companion started on the ground — the pad whose charging area it is in."""
        if self.autopilot.in_air:
            return ""
        judged = self.standing_on()
        pos = self.position
        if judged or pos is None:
            return judged
        r = self.planner.thresholds.pad_radius
        return next((n for n, p in self.world.charging_pads.items() if horizontal_distance(pos, p) <= r), "")

    def forget_pad_choice(self) -> None:
        """The emergency's own pad choice ends (it took off charged, or the planner named
        another pad)."""
        self.pad_choice = self.pad_refused = self.pad_hold = ""

    def nearest_pad(self) -> tuple[str, Vec3] | None:
        pos = self.position
        return nearest_pad(self.world, pos, self.free_pads()) if pos else None

    # -- writing -------------------------------------------------------------------

    def set_held_tool(self, tool: str) -> None:
        """Pick, drop or hand over: the autopilot may want the payload (the stub's battery model)."""
        self.held_tool = tool
        setter = getattr(self.autopilot, "set_payload", None)
        if setter is not None:
            mass = self.world.tools[tool].mass if tool in self.world.tools else 0.0
            task = asyncio.get_running_loop().create_task(setter(mass))
            self._background.add(task)
            task.add_done_callback(self._background.discard)

    def mark_started(self) -> None:
        """A node began working on the head task: from now on losing it is a HALTED result."""
        h = self.head()
        if h is not None and self._started != (h.id, h.type.value):
            self._started = (h.id, h.type.value)
            self._flight_failures = 0
            self.log.event("task_started", task=h.id, type=h.type.value)

    def finish_task(self, entry: Assignment, outcome: TaskOutcome, cause: str = "") -> None:
        """The head task ended: report it and take it off the queue."""
        if self.queue and (self.queue[0] is entry or (self.queue[0].id, self.queue[0].type) == (entry.id, entry.type)):
            self.queue.pop(0)  # the head: this entry, or the same task's in a queue received meanwhile
        elif entry in self.queue:
            self.queue.remove(entry)
        if self._started == (entry.id, entry.type.value):
            self._started = None
        self._flight_failures = 0
        self.visited.pop((entry.id, entry.type.value), None)
        self.log.event("task_result", task=entry.id, type=entry.type.value, outcome=outcome.name.lower(),
                       cause=cause, queue_version=self.queue_version)
        self.uplink.task_result(entry.id, self.queue_version, outcome, cause)
        h = self.head()
        if h is not None:
            self.log.info("", f"{h.id}: {h.type.thesis_name}")

    def _report_preempted(self, new_head: Assignment | None, cause: str) -> None:
        """The task being worked on is no longer first: the planner hears it was halted."""
        if self._started is None:
            return
        if new_head is not None and (new_head.id, new_head.type.value) == self._started:
            return
        tid, ttype = self._started
        self._started = None
        self._flight_failures = 0
        self.log.event("task_result", task=tid, type=ttype, outcome="halted", cause=cause,
                       queue_version=self.queue_version)
        self.uplink.task_result(tid, self.queue_version, TaskOutcome.HALTED, cause)

    def set_queue(self, version: int, entries: list[Assignment]) -> None:
        """A new queue from the planner (thesis `newTaskList`)."""
        self._report_preempted(entries[0] if entries else None, "replan")
        old_keys = {(e.id, e.type.value) for e in entries}
        for key in list(self.visited):
            if key not in old_keys:
                del self.visited[key]
        self.queue = list(entries)
        self.queue_version = version
        self.pad_given_up = ""  # a new plan: the pad may be tried again
        self.parked_for_pad = ""  # and a vehicle parked for want of a pad goes by it
        head = entries[0] if entries else None
        if head is not None and head.type is TaskType.RECHARGE and head.task.pad != self.pad_refused:
            self.forget_pad_choice()  # the planner chose a pad other than the one found taken: follow it
        self.log.info("newTaskList", f"Received a NewTaskList ({len(entries)} tasks, version {version})")
        self.log.event("queue", version=version, tasks=[e.to_dict() for e in entries])
        if entries:
            self.log.info("", f"{entries[0].id}: {entries[0].type.thesis_name}")

    def empty_queue(self, cause: str) -> None:
        """Emergency protocol (§4.3.1) and mission over: drop every task."""
        self._report_preempted(None, cause)
        if self.queue:
            self.log.event("queue_emptied", cause=cause, tasks=[e.id for e in self.queue])
        self.queue = []
        self.visited.clear()

    def flight_failed(self, tag: str, error: Exception) -> None:
        """A move failed: a BT failure, journaled; the task fails after repeated failures."""
        self.log.warn(tag, f"flight failed: {error}")
        self.flight_retry_at = self.clock.now() + FLIGHT_RETRY_DELAY
        self.log.event("flight_failure", node=tag, error=str(error))
        h = self.head()
        if h is None or self._started != (h.id, h.type.value):
            return
        self._flight_failures += 1
        if self._flight_failures >= MAX_FLIGHT_FAILURES:
            self.finish_task(h, TaskOutcome.FAILURE, f"flight: {error}"[:64])


def _traffic(entries: list) -> list[Traffic]:
    return [Traffic(f"vehicle {e.sysid}", e.position, e.goal, e.state, e.priority, e.sysid) for e in entries]
