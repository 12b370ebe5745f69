"""The High-Level Planner as an event machine (thesis §3.4, §4.2, Codes 4.1–4.6).

Why socket-free: every decision (intake, replan, what to send to whom, Code 4.5's
result handling, mission over) is made here from plain method calls, and the effects go
to an `Outbox`; the network wiring (gcs/server.py) only decodes frames into these calls
and the outbox into frames. Tests drive this class directly, with a recording outbox.

Replans are coalesced: events call `request_replan(reason)` and the runtime calls
`flush()` once the current burst of datagrams is handled (Code 5.19 shows two
battery-enough notices followed by one allocation).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol

from acw.config import Fleet, PlannerConfig
from acw.energy import battery_enough as energy_battery_enough
from acw.energy import queue_levels
from acw.geometry import Vec3, horizontal_distance
from acw.status import (
    AgentStatus,
    BtStatus,
    GcsInfo,
    ObstacleStatus,
    PermissionWait,
    PlanSummary,
    StatusDocument,
    TaskStatus,
)
from acw.tasks import (
    AcwType,
    Assignment,
    IntakeResult,
    Task,
    TaskError,
    TaskOutcome,
    TaskState,
    TaskType,
    check_id,
    task_from_dict,
)
from acw.world import World
from gcs.journal import Journal, allocation_lines, console, describe_task
from gcs.planner import AgentState, Plan, Snapshot
from gcs.planning import Planner, plan_snapshot, timeline_step
from gcs.registry import Agent, Registry, Telemetry
from gcs.store import Store, StoredTask
from gcs.traffic import SEEN_WITHIN, Obstacle, airborne, companionless, near, withheld_waypoints


class Outbox(Protocol):
    """What the service asks the link to do. Each call returns at once (fire and forget:
    the link layer retries acknowledged messages by itself)."""

    def send_queue(self, agent: Agent, version: int, queue: Sequence[Assignment]) -> None: ...
    def send_permission(self, agent: Agent, task_id: str) -> None: ...
    def send_mission_over(self) -> None: ...
    def send_humans(self, humans: Mapping[str, Vec3]) -> None: ...
    def forget(self, agent: Agent) -> None: ...


class NullOutbox:
    def send_queue(self, agent: Agent, version: int, queue: Sequence[Assignment]) -> None: ...
    def send_permission(self, agent: Agent, task_id: str) -> None: ...
    def send_mission_over(self) -> None: ...
    def send_humans(self, humans: Mapping[str, Vec3]) -> None: ...
    def forget(self, agent: Agent) -> None: ...


@dataclass
class Answer:
    """The result of an operator command: what the acknowledgement carries."""

    result: IntakeResult
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.result is not IntakeResult.REJECTED


# Task-result causes (the link layer's cause text/enum, normalised to these words).
CAUSE_BATTERY = "battery"
CAUSE_REPLAN = "replan"
# A learned drain ratio below this is noise (whole-percent telemetry), not a faster battery.
DRIFT_RATIO = 1.2
# A landed vehicle this close (metres, horizontally) to a pad stands on it (the companion lands
# within thresholds.near_pad of the pad; the stub charges within 0.5 m).
ON_PAD = 0.75
# Causes after which the companion holds an empty queue (onboard/emergency.py).
EMPTYING_CAUSES = frozenset({"battery", "planner_lost", "failsafe"})
# Queues remembered per agent (the last versions sent), to know which waypoints a result about
# an older queue covered.
SENT_HISTORY = 8
# An image's waypoint travels as float32 (ACW_IMAGE_TAKEN): it is the task's waypoint nearest
# to it, if within this many metres (float32 is good to ~0.5 mm 4 km from the origin).
IMAGE_MATCH = 1e-3


@dataclass
class Blockage:
    """A companion's ACW_BLOCKED: it holds, on its way to `point`, for vehicle `blocker`.
    Lasts while the blocker is airborne within the clearance of the point (docs/gcs.md,
    "Blockages"); the blocked agent's next report replaces it."""

    agent: str
    task: str
    blocker: int
    point: Vec3
    held: float
    since: float


class GcsService:
    def __init__(
        self,
        world: World,
        config: PlannerConfig,
        store: Store,
        *,
        fleet: Fleet | None = None,
        policy: str | None = None,
        planner: Planner = plan_snapshot,
        outbox: Outbox | None = None,
        journal: Journal | None = None,
        now: Callable[[], float] = time.monotonic,
        auto_permit_after: float | None = None,
        quiet: bool = False,
    ) -> None:
        self.world, self.config, self.store, self.fleet = world, config, store, fleet
        self.policy = policy or config.policy
        self.planner = planner
        self.outbox: Outbox = outbox or NullOutbox()
        self.now = now
        self.journal = journal or Journal(None, store, now)
        self.registry = Registry(world, fleet, config.energy)
        self.registry.load_humans(store.humans())
        self.auto_permit_after = auto_permit_after if auto_permit_after is not None else config.timing.auto_permit_after
        self.quiet = quiet
        self.plan_version = int(store.get_meta("plan_version", "0") or 0)
        self.last_plan: Plan | None = None  # the last replan's (None: none yet)
        self.last_plan_time: float | None = None  # sim time of the last replan (timeline origin)
        self.mission_over = store.get_meta("mission_over") == "1"
        self.ended = False
        self.permissions: dict[str, tuple[str, float]] = {}  # agent -> (task id, requested at)
        self.granted: set[tuple[str, str]] = set()  # (agent, task) the operator already permitted
        self._replan_reasons: list[str] = []
        self._energy_flagged: dict[str, int] = {}  # agent -> queue version already reported infeasible
        self.blockages: dict[str, Blockage] = {}  # blocked agent -> its last report, while it lasts
        # agent -> (pad, sysid of the vehicle standing on it): a pad the agent reported taken
        # (ACW_BLOCKED, PAD_OCCUPIED); the planner may move its recharge elsewhere while it lasts.
        self.refused_pads: dict[str, tuple[str, int]] = {}
        self.obstacles: tuple[Obstacle, ...] = ()  # as of the last check_obstacles()
        # task id -> {waypoint: sysids of the obstacles near it}: left out of the planner's input.
        self.withheld: dict[str, dict[Vec3, tuple[int, ...]]] = {}
        self._near_workers_seen: set[tuple[str, Vec3, tuple[str, ...]]] = set()  # (task, waypoint, workers)
        self._sent: dict[str, dict[int, tuple[Assignment, ...]]] = {}  # agent -> version -> queue (SENT_HISTORY)
        self.replans = 0
        self.sent_queues = 0
        self.on_flush_needed: Callable[[], None] = lambda: None

    # -- logging -----------------------------------------------------------------------

    def log(self, level: str, text: str) -> None:
        if not self.quiet:
            console(level, text)

    def start(self) -> None:
        """Code 4.1 steps 1-4 are the constructor; this reports what was recovered."""
        for st in self.store.tasks():
            self._succeed_if_imaged(st, "")
        live = self.store.tasks()
        self.journal.event("gcs_started", policy=self.policy, recovered=[t.id for t in live],
                           plan_version=self.plan_version, mission_over=self.mission_over)
        if live:
            self.log("INFO", f"[Planner] Recovered {len(live)} unfinished tasks from the database: "
                             + ", ".join(t.id for t in live))
        self.log("INFO", "[Planner] Initialization complete")

    # -- task intake (Code 4.2) --------------------------------------------------------

    def intake(self, data: Mapping[str, Any] | Task) -> Answer:
        """Validate, store durably, then (coalesced) replan. The caller acknowledges after."""
        if self.mission_over:
            return self._reject(data, "the mission is over: no new tasks are accepted")
        try:
            task = data if isinstance(data, Task) else task_from_dict(
                data, self.world, max_monitor_number=self.config.max_monitor_number)
            if isinstance(data, Task):
                from acw.tasks import validate_task
                if task.type is TaskType.RECHARGE:
                    raise TaskError("recharge tasks are created by the planner only")
                validate_task(task, self.world, max_monitor_number=self.config.max_monitor_number)
        except TaskError as e:
            return self._reject(data, str(e))
        with self.store.transaction():
            result, old = self.store.intake(task)
            self.journal.event("task_received", task=task.to_dict(), result=result.name.lower(),
                               replaced=old.task.type.value if old and result is IntakeResult.REPLACED else None)
        humans, tools = self.registry.humans, self.world.tools
        if result is IntakeResult.REPLACED and old:
            self.log("WARN", f"[incomingTask] Duplicated ID. An unfinished task is going to be deleted: "
                             f"{old.id}({old.task.type.thesis_name})")
        if result is IntakeResult.UPDATED:
            self.log("INFO", "[incomingTask] Task Params Updated. Allocating tasks...")
        else:
            self.log("INFO", "[incomingTask] Received a New Task:\n"
                             + describe_task(task, humans, tools, self.world.tool_position))
            self.log("INFO", "[incomingTask] Allocating tasks...")
        self.request_replan("task_changed" if result is not IntakeResult.ACCEPTED else "task_new")
        reason = {IntakeResult.ACCEPTED: "accepted", IntakeResult.UPDATED: "parameters updated",
                  IntakeResult.REPLACED: f"replaced the unfinished {old.task.type.value if old else ''} task {task.id}"}[result]
        updated = self.store.get(task.id) if result is IntakeResult.UPDATED else None
        if updated is not None and self._succeed_if_imaged(updated, ""):
            # The update kept only waypoints already imaged (an update keeps their progress).
            reason += "; every waypoint was already imaged: the task succeeded"
        return Answer(result, reason)

    def _succeed_if_imaged(self, st: StoredTask, agent_id: str) -> bool:
        """A live inspection whose every waypoint is done ends SUCCEEDED (journaled `by:
        images`): never left for a replan to plan whole again. True if it did."""
        if st.state.final or st.task.type is not TaskType.INSPECT or _undone(st):
            return False
        with self.store.transaction():
            self.store.set_state(st.id, TaskState.SUCCEEDED)
            self.journal.event("task_succeeded", id=st.id, agent=agent_id or None, by="images")
        self.log("INFO", f"[Planner] {st.id}(InspectTask) SUCCEEDED: every waypoint already imaged")
        return True

    def _reject(self, data: Any, reason: str) -> Answer:
        tid = data.id if isinstance(data, Task) else (data.get("id") if isinstance(data, Mapping) else None)
        self.journal.event("task_rejected", id=str(tid) if tid is not None else None, reason=reason)
        self.log("WARN", f"[incomingTask] Task rejected: {reason}")
        return Answer(IntakeResult.REJECTED, reason)

    def cancel(self, task_id: str) -> Answer:
        st = self.store.get(task_id) if isinstance(task_id, str) else None
        if st is None or st.state.final:
            reason = f"no unfinished task with id {task_id!r}"
            self.journal.event("cancel_rejected", id=task_id, reason=reason)
            return Answer(IntakeResult.REJECTED, reason)
        with self.store.transaction():
            self.store.set_state(task_id, TaskState.CANCELLED, "cancelled by the operator")
            self.journal.event("task_cancelled", id=task_id)
        self.log("WARN", f"[incomingTask] Task cancelled by the operator: {task_id}({st.task.type.thesis_name})")
        self.request_replan("task_cancelled")
        return Answer(IntakeResult.CANCELLED, "cancelled")

    # -- humans ------------------------------------------------------------------------

    def move_human(self, hid: str, pos: Sequence[float]) -> Answer:
        if hid not in self.registry.humans:
            return Answer(IntakeResult.REJECTED, f"unknown human {hid!r} (known: {', '.join(sorted(self.registry.humans))})")
        try:
            p = tuple(float(c) for c in pos)
        except (TypeError, ValueError):
            return Answer(IntakeResult.REJECTED, "position must be three numbers")
        if len(p) != 3 or not all(math.isfinite(c) for c in p):
            return Answer(IntakeResult.REJECTED, "position must be three finite numbers")
        if not self.world.in_bounds(p):  # type: ignore[arg-type]
            return Answer(IntakeResult.REJECTED, f"position {list(p)} is outside the world's bounds")
        with self.store.transaction():
            self.store.set_human(hid, p)  # type: ignore[arg-type]
            self.journal.event("human_moved", id=hid, position=list(p))
        self.registry.move_human(hid, p)  # type: ignore[arg-type]
        self.log("INFO", f"[humanTracker] {hid} moved to {p[0]:g}, {p[1]:g}, {p[2]:g}")
        self.outbox.send_humans(self.registry.humans)
        self.request_replan("human_moved")
        return Answer(IntakeResult.UPDATED, "moved")

    # -- agents (Codes 4.3, 4.6) ---------------------------------------------------------

    def on_beacon(self, agent_id: str, atype: AcwType, sysid: int, compid: int, *,
                  battery_enough: bool = True, held_version: int = 0, holding: str = "",
                  session: int | None = None, current_task: str = "", state: int = 0) -> Agent | None:
        try:
            check_id(agent_id, "agent id")
        except TaskError:
            return None
        now = self.now()
        existing = self.registry.agents.get(agent_id)
        if existing is not None and existing.sysid != sysid:
            # Another vehicle claims the same agent id: keep the first (never let it steal the queue).
            self.journal.event("agent_id_conflict", id=agent_id, sysid=sysid, owner=existing.sysid)
            return None
        old = self.registry.agents.get(agent_id)
        agent, new = self.registry.beacon(agent_id, atype, sysid, compid, now, battery_enough=battery_enough,
                                          held_version=held_version, holding=holding, session=session,
                                          current_task=current_task, state=state)
        if new and old is not None:
            self.journal.event("agent_restarted", id=agent_id)
            self.outbox.forget(old)
        if new:
            self.log("INFO", f"[beaconCallback] New Agent connected: {agent_id}")
            self.journal.event("agent_connected", id=agent_id, type=atype.value, sysid=sysid,
                               battery_enough=battery_enough)
            if self.mission_over:
                self.outbox.send_mission_over()
            else:
                self.request_replan("agent_connected")
            return agent
        if agent.queue is not None and held_version == agent.queue_version:
            agent.acked_version = max(agent.acked_version, held_version)  # its beacon says it holds it
        if agent.battery_enough != battery_enough:
            # The acknowledged change message may still be on its way; the beacon says it too.
            self.on_battery_enough(agent_id, battery_enough)
        return agent

    def check_timeouts(self) -> list[str]:
        """Code 4.6, run from the main loop at the beacon rate."""
        lost = self.registry.timed_out(self.now(), self.config.timing.beacon_timeout)
        for a in lost:
            self.log("WARN", f"[checkBeaconsTimeout] Beacon Timeout. {a.id} disconnected.")
            self.journal.event("agent_lost", id=a.id, sysid=a.sysid)
            self.permissions.pop(a.id, None)
            self._energy_flagged.pop(a.id, None)
            self.outbox.forget(a)
        if lost and not self.mission_over:
            self.log("INFO", f"[checkBeaconsTimeout] Connected Agents: {len(self.registry.agents)}. Perform Task Allocation:")
            self.request_replan("agent_lost")
        return [a.id for a in lost]

    # -- feedback from companions (Codes 4.4, 4.5) ---------------------------------------

    def on_battery_enough(self, agent_id: str, enough: bool) -> None:
        agent = self.registry.agents.get(agent_id)
        if agent is None:
            return
        if agent.battery_enough == enough:
            return  # a retry or the beacon repeating what we know
        agent.battery_enough = enough
        self.log("WARN", f"[batteryEnoughCB] ({agent_id}) Noticed that battery_enough_ = {str(enough).lower()}")
        self.journal.event("battery_enough", id=agent_id, enough=enough)
        self.request_replan("battery_enough_true" if enough else "battery_enough_false")

    def on_task_result(self, agent_id: str, task_id: str, outcome: TaskOutcome, cause: str = "",
                       queue_version: int | None = None) -> None:
        """Code 4.5. `queue_version` is the companion's queue version when the task ended
        (ACW_TASK_RESULT.queue_version; None: unknown, taken as the one we last sent).

        Why the version matters: the mirror (`agent.queue`) is what we last sent, and a result
        about an older version must not edit it. A battery halt reported after the replan
        already sent [recharge_1, task_3] would otherwise clear the mirror to [] while the
        companion holds the new queue (Code 5.19's event in `phase2_default`)."""
        agent = self.registry.agents.get(agent_id)
        current = self._result_is_current(agent, queue_version)
        st = self.store.get(task_id)
        tname = st.task.type.thesis_name if st else "?"
        self.journal.event("task_result", agent=agent_id, id=task_id, outcome=outcome.name.lower(), cause=cause,
                           queue_version=queue_version, current=current)
        if st is None or st.state.final:
            if self._planned_result(agent, task_id, outcome, cause, current):
                return
            # Harmless: a task already finished (typically one its images completed before
            # this result came) is not touched again.
            reason = "no unfinished task with this id" if st is None else f"the task already {st.state.value}"
            if agent is not None and not current:
                # Typically a Recharge whose success crossed the replan that already dropped it.
                reason += f" (about queue version {queue_version}; {agent_id} was since sent {agent.queue_version})"
            self.journal.event("task_result_ignored", agent=agent_id, id=task_id, reason=reason)
            return
        queue = agent.queue or () if agent else ()
        mine = next((e for e in queue if e.id == task_id), None)
        if outcome is TaskOutcome.SUCCESS:
            self.log("INFO", f"[taskResultCB] ({agent_id}) {task_id}({tname}) SUCCEEDED. Reallocating just in case...")
            if st.task.type is TaskType.INSPECT:
                # An inspection ends when every waypoint is done, not at its first inspector (one
                # of several, or one planned without waypoints withheld for an obstacle). What
                # this one imaged: its share of the queue the result is about; when that queue
                # is not known (a GCS restarted since), only what its images said.
                held = mine if current and mine is not None else self._sent_entry(agent_id, queue_version, task_id)
                share = (held.waypoints or held.task.waypoints) if held is not None else ()
                with self.store.transaction():
                    if share:
                        st = self.store.mark_done_waypoints(task_id, share) or st
                    left = _undone(st)
                    if left:
                        self.journal.event("task_progress", id=task_id, agent=agent_id, remaining=len(left))
                if left:
                    if current:
                        self._drop_from_queue(agent, task_id)
                    self.request_replan("task_succeeded")
                    return
            with self.store.transaction():
                self.store.set_state(task_id, TaskState.SUCCEEDED)
                self.journal.event("task_succeeded", id=task_id, agent=agent_id)
            if current:
                self._drop_from_queue(agent, task_id)  # the companion pops it itself (Code 4.5)
            self.request_replan("task_succeeded")
            return
        # FAILURE or HALTED (Code 4.5 step 3)
        if self._halted(agent, agent_id, task_id, tname, cause, current):
            return
        front = bool(queue) and queue[0].id == task_id
        if outcome is TaskOutcome.HALTED or cause.startswith(CAUSE_REPLAN) or not front:
            self.log("INFO", f"[taskResultCB] {task_id} ({tname}) in {agent_id} FAILED but seems to be planned")
            self.journal.event("task_halted", id=task_id, agent=agent_id, cause=cause or "replan")
            return
        self.log("WARN", f"[taskResultCB] ({agent_id}) {task_id}({tname}) FAILED. The task is deleted.")
        with self.store.transaction():
            self.store.set_state(task_id, TaskState.FAILED, cause or f"failed on {agent_id}")
            self.journal.event("task_failed", id=task_id, agent=agent_id, cause=cause)
        # Unlike a success, the companion keeps a failed task (Code 4.5): the replan's new
        # queue (without it) is what removes it there.
        self.request_replan("task_failed")

    def on_image(self, agent_id: str, task_id: str, waypoint: Sequence[float], position: Sequence[float] | None = None,
                 *, queue_version: int | None = None) -> None:
        """ACW_IMAGE_TAKEN: `agent_id` imaged `waypoint` of inspection `task_id` (docs/gcs.md,
        "Inspection progress"). The waypoint (float32 on the wire) is the task's nearest one
        within IMAGE_MATCH; it is stored done — committed before this returns — and journaled
        (`image`), and no replan ever plans it again. Completing the set ends the task
        SUCCEEDED here, whether its inspector's result comes or not. Anything else is
        journaled `image_ignored` with the reason and changes nothing.

        Why not a replan per image: the inspector moves on to its next waypoint by itself, and
        a replan would only send it its own queue minus what it just did (and cost a planner
        run per waypoint). A replan is asked for only when the image changes what somebody
        would fly: the waypoint is planned for another agent, or for this one in a queue sent
        after the image was taken (a companion that emptied its queue or restarted forgets its
        images; the queue it holds may have been planned without this one)."""
        st = self.store.get(task_id)
        where = [float(c) for c in waypoint]
        if st is None:
            reason = "unknown task"
        elif st.state.final:
            reason = f"the task already {st.state.value}"
        elif st.task.type is not TaskType.INSPECT:
            reason = f"not an inspection ({st.task.type.value})"
        else:
            reason = ""
        match = nearest_waypoint(st.task.waypoints, where, IMAGE_MATCH) if st is not None and not reason else None
        if st is None or match is None:
            reason = reason or f"no waypoint of the task within {IMAGE_MATCH:g} m"
            # A finished task is the usual race (its result came first); anything else is a fault.
            self.log("INFO" if st is not None and st.state.final else "WARN",
                     f"[imageCB] ({agent_id}) image of {task_id} at ({_p(where)}) ignored: {reason}")
            self.journal.event("image_ignored", agent=agent_id, task=task_id,
                               waypoint=[c if math.isfinite(c) else None for c in where], reason=reason)
            return
        new = match not in st.done
        seen_at = _finite(position)
        with self.store.transaction():
            if new:
                st = self.store.mark_done_waypoints(task_id, [match]) or st
            left = _undone(st)
            replan = self._image_replans(agent_id, task_id, match, queue_version) if new and left else ""
            self.journal.event("image", agent=agent_id, task=task_id, waypoint=list(match), position=seen_at,
                               new=new, done=len(st.task.waypoints) - len(left), remaining=len(left),
                               replan=replan)
            if not left:
                self.store.set_state(task_id, TaskState.SUCCEEDED)
                self.journal.event("task_succeeded", id=task_id, agent=agent_id, by="images")
        if new:  # else a waypoint already known done: a second image, or one after its inspector's result
            self.log("INFO", f"[imageCB] ({agent_id}) {task_id}: waypoint ({_p(match)}) imaged, {len(left)} left")
        if not left:
            self.log("INFO", f"[imageCB] ({agent_id}) {task_id}(InspectTask) SUCCEEDED: every waypoint imaged. "
                             "Reallocating...")
            agent = self.registry.agents.get(agent_id)
            mine = next((e for e in (agent.queue or ()) if e.id == task_id), None) if agent else None
            if mine is not None and self._result_is_current(agent, queue_version):
                # Its last image: the companion pops the task itself (its result follows, harmless).
                self._drop_from_queue(agent, task_id)
            self.request_replan("task_succeeded")
        elif replan:
            self.request_replan("image")

    def _sent_entry(self, agent_id: str, version: int | None, task_id: str) -> Assignment | None:
        """The entry for `task_id` of the queue `version` sent to `agent_id`, if remembered."""
        queue = self._sent.get(agent_id, {}).get(version) if version is not None else None
        return next((e for e in queue or () if e.id == task_id), None)

    def _image_replans(self, agent_id: str, task_id: str, w: Vec3, queue_version: int | None) -> str:
        """Why a new done waypoint changes what somebody flies ("": nobody would fly to it again)."""
        for a in self.registry.connected():
            for e in a.queue or ():
                if e.id != task_id or w not in (e.waypoints or e.task.waypoints):
                    continue
                if a.id != agent_id:
                    return f"planned for {a.id}"
                if not self._result_is_current(a, queue_version):
                    return f"{agent_id} was since sent queue version {a.queue_version}"
        return ""

    @staticmethod
    def _result_is_current(agent: Agent | None, queue_version: int | None) -> bool:
        """Does a result refer to the queue version the mirror holds? Unknown (None) counts as
        yes, so callers without a version behave as before."""
        if agent is None:
            return False
        return queue_version is None or agent.queue is None or queue_version == agent.queue_version

    def _halted(self, agent: Agent | None, agent_id: str, task_id: str, tname: str, cause: str,
                current: bool) -> bool:
        """The emergency protocol's halts (battery, planner lost, failsafe): True when handled."""
        if cause not in EMPTYING_CAUSES:
            return False
        if agent is not None and current:
            # The companion emptied the queue we mirror: mirror it, so the next plan's diff is
            # against what it really holds. A halt of an older version leaves the mirror alone:
            # the newer queue we sent since then is what the companion gets and holds.
            agent.queue = ()
        if cause == CAUSE_BATTERY:
            self.log("INFO", f"[taskResultCB] {task_id} ({tname}) in {agent_id} FAILED due to low battery.")
            self.journal.event("task_halted", id=task_id, agent=agent_id, cause=cause)
            return True  # planned, or handled by the battery-enough callback (Code 4.4)
        # It lost the planner (or its autopilot failed safe) but we hear it: give it its work back.
        self.log("WARN", f"[taskResultCB] {task_id} ({tname}) in {agent_id} halted ({cause}): "
                         "its queue was emptied")
        self.journal.event("task_halted", id=task_id, agent=agent_id, cause=cause)
        self.request_replan("agent_emptied_queue")
        return True

    def _planned_result(self, agent: Agent | None, task_id: str, outcome: TaskOutcome, cause: str,
                        current: bool) -> bool:
        """A result for a planner-created entry (a Recharge: never in the store): True when handled.

        Why: the companion pops a finished Recharge itself; ignoring its result left
        [recharge_1, task_3] as the mirror (and the plan's starting point) while the
        companion already monitored. Success or failure pops it from that agent's mirror
        and replans, as Code 4.5 does for any task ("reallocating just in case")."""
        entry = next((e for e in (agent.queue or ()) if e.id == task_id), None) if agent else None
        if agent is None or entry is None or entry.type is not TaskType.RECHARGE:
            return False
        tname = entry.type.thesis_name
        if outcome is TaskOutcome.HALTED or cause in EMPTYING_CAUSES:
            if not self._halted(agent, agent.id, task_id, tname, cause, current):
                self.log("INFO", f"[taskResultCB] {task_id} ({tname}) in {agent.id} FAILED but seems to be planned")
                self.journal.event("task_halted", id=task_id, agent=agent.id, cause=cause or "replan", planned=True)
            return True
        if current:
            self._drop_from_queue(agent, task_id)  # finish_task pops it on either outcome
        if outcome is TaskOutcome.SUCCESS:
            self.log("INFO", f"[taskResultCB] ({agent.id}) {task_id}({tname}) SUCCEEDED. Reallocating just in case...")
            self.journal.event("task_succeeded", id=task_id, agent=agent.id, planned=True)
            self.request_replan("task_succeeded")
        else:
            self.log("WARN", f"[taskResultCB] ({agent.id}) {task_id}({tname}) FAILED. Reallocating...")
            self.journal.event("task_failed", id=task_id, agent=agent.id, cause=cause, planned=True)
            self.request_replan("task_failed")
        return True

    def _standing_on(self, a: Agent) -> str:
        """The pad the vehicle stands on now ("" if none): the planner books it until the vehicle
        takes off (a pad holds one vehicle at a time)."""
        return self._pad_under(a.sysid)

    def _pad_under(self, sysid: int) -> str:
        """The pad vehicle `sysid` stands on by its telemetry, companion or not ("" if none)."""
        t = self.registry.telemetry.get(sysid)
        if t is None or t.position is None or t.landed != 1:
            return ""
        for name, p in self.world.charging_pads.items():
            if horizontal_distance(t.position, p) <= ON_PAD:
                return name
        return ""

    def _held_pad(self, a: Agent) -> str:
        """The pad an agent holds now: the one of the Recharge at the front of its queue, else
        the one it stands on. The planner keeps it that agent's pad, so a replan never sends a
        vehicle flying to or charging on a pad to another one because a vehicle earlier in the
        list came near it (one pad per vehicle; seen in `stress`: a vehicle at 11 % moved from
        pad to pad until its battery ran out)."""
        q = a.queue or ()
        if q and q[0].type is TaskType.RECHARGE and q[0].task.pad in self.world.charging_pads \
                and not self._refused(a, q[0].task.pad):
            return q[0].task.pad
        return self._standing_on(a)

    @staticmethod
    def _running(a: Agent) -> str | None:
        """What the companion runs (its beacon), if it is in the queue we gave it; else the
        planner's default (the queue's first entry)."""
        if a.current_task and any(e.id == a.current_task for e in a.queue or ()):
            return a.current_task
        return None

    def snapshot(self, agents: Sequence[Agent], live: Sequence[StoredTask]) -> Snapshot:
        """The planner's input: `agents` in connection order, what is left of each live task."""
        states = tuple(
            AgentState(a.id, a.type, self.registry.position(a), self.registry.battery(a), a.battery_enough,
                       a.queue or (), a.holding, self._drain_ratio(a), self._running(a), self._held_pad(a),
                       self._standing_on(a))
            for a in agents)
        views = (self._planned_view(t) for t in live)
        return Snapshot(states, tuple(v for v in views if v is not None), self.world, self.config,
                        dict(self.registry.humans))

    def _drain_ratio(self, a: Agent) -> float:
        t = self.registry.telemetry.get(a.sysid)
        return t.drain_ratio if t is not None else 1.0

    def _drop_from_queue(self, agent: Agent | None, task_id: str) -> None:
        """The companion removes a finished entry itself; mirror it so the diff stays true. Only
        the first entry of that id: an inspection may come in parts, a recharge between each
        two, and the companion pops the part it finished (the first)."""
        if agent is not None and agent.queue is not None:
            q = agent.queue
            i = next((n for n, e in enumerate(q) if e.id == task_id), None)
            if i is not None:
                agent.queue = q[:i] + q[i + 1:]

    def on_queue_held(self, agent_id: str, version: int) -> None:
        """The reliable transfer finished: the companion holds `version` whole."""
        agent = self.registry.agents.get(agent_id)
        if agent is None:
            return
        agent.acked_version = max(agent.acked_version, version)
        self.journal.event("queue_held", id=agent_id, version=version)

    def unsynced(self) -> list[Agent]:
        """Agents that do not hold the queue last sent to them (a transfer that failed)."""
        return [a for a in self.registry.connected() if a.queue is not None and a.acked_version != a.queue_version]

    def on_bt_status(self, agent_id: str, status: BtStatus) -> None:
        agent = self.registry.agents.get(agent_id)
        if agent is not None:
            agent.bt = status

    # -- telemetry and the learned energy model ----------------------------------------------

    def on_telemetry(self, sysid: int, *, position: Vec3 | None = None, battery: float | None = None,
                     landed: int | None = None, armed: bool | None = None, mode: str | None = None) -> None:
        t = self.registry.vehicle(sysid)
        now = self.now()
        before = t.battery
        if position is not None:
            t.position = position
        if battery is not None:
            t.battery = battery
        if landed is not None:
            t.landed = landed
        if armed is not None:
            t.armed = armed
        if mode is not None:
            t.mode = mode
        t.last_seen = now
        if battery is not None and not t.learn(now, self.config.energy):
            # Set, swapped or faked, not drained: journaled so a campaign can tell it from a drain.
            a = self.registry.by_sysid(sysid)
            self.journal.event("battery_jump", id=a.id if a else None, sysid=sysid,
                               before=before, after=battery, drain_ratio=round(t.drain_ratio, 3))

    def check_energy(self) -> list[str]:
        """Thesis §3.4 "battery drain faster than expected": with each vehicle's learned drain,
        can it still finish its queue and reach a pad with the reserve? Replan once per queue."""
        flagged = []
        for a in self.registry.connected():
            if not a.queue or not a.battery_enough or self._energy_flagged.get(a.id) == a.queue_version:
                continue
            t = self.registry.telemetry.get(a.sysid)
            if t is None or t.drain is None or t.battery is None or t.drain_ratio <= DRIFT_RATIO:
                continue
            model = t.drain.model()
            if self._feasible(a, model):
                continue
            self._energy_flagged[a.id] = a.queue_version
            flagged.append(a.id)
            self.log("WARN", f"[energyModel] ({a.id}) drains {t.drain_ratio:.2f}x faster than planned: "
                             "its queue is no longer feasible")
            self.journal.event("energy_infeasible", id=a.id, drain_ratio=round(t.drain_ratio, 3),
                               battery=t.battery)
        if flagged:
            self.request_replan("energy_infeasible")
        return flagged

    def _feasible(self, a: Agent, model: Any) -> bool:
        queue = [e for e in (a.queue or ()) if e.type is not TaskType.RECHARGE]
        if any(e.type is TaskType.RECHARGE for e in (a.queue or ())):
            return True  # the planner already sends it to a pad
        pos, battery = self.registry.position(a), self.registry.battery(a)
        try:
            levels = queue_levels(model, queue, pos, battery, self.world, holding=a.holding,
                                  humans=self.registry.humans)
        except (KeyError, ValueError):
            return True
        if not levels:
            return True
        if any(level < model.reserve for _, level in levels):
            return False
        end, last = levels[-1][0], levels[-1][1]
        return energy_battery_enough(model, None, end.end, last, self.world, holding=end.holding)

    # -- blockages and obstacles (docs/gcs.md, "Blockages") -----------------------------------

    def on_blocked(self, agent_id: str, task_id: str, blocker: int, goal: Vec3 | None, held: float) -> None:
        """A companion's ACW_BLOCKED: it has held for vehicle `blocker` longer than max_hold on
        its way to `goal` (None: garbled) and keeps holding. While the blocker stays within the
        clearance of that point it is an obstacle: the inspection waypoints near it are
        withheld from the plan, so the replan sends the blocked agent elsewhere. A monitoring
        slot, a delivery or a pad cannot be withheld: `blocked_unresolved` (holding is safe)."""
        if agent_id not in self.registry.agents:
            return
        now = self.now()
        where = "?" if goal is None else _p(goal)
        self.log("WARN", f"[blockage] ({agent_id}) held {held:.0f} s for vehicle {blocker} on its way to "
                         f"({where}) for {task_id or 'no task'}")
        self.journal.event("blocked", agent=agent_id, blocker=blocker, task=task_id,
                           goal=list(goal) if goal is not None else None, held=round(held, 3))
        t = self.registry.telemetry.get(blocker)
        at_point = (goal is not None and t is not None and t.position is not None and airborne(t, now)
                    and near(t.position, goal, self.config.flight.clearance)
                    and blocker != self.registry.agents[agent_id].sysid)
        if at_point and goal is not None:
            self.blockages[agent_id] = Blockage(agent_id, task_id, blocker, goal, held, now)
        else:
            self.blockages.pop(agent_id, None)  # an older report of it no longer holds
        self.check_obstacles(replan=True)
        reason = self._unresolved(agent_id, task_id, blocker, goal, t, at_point)
        if reason:
            self.log("WARN", f"[blockage] ({agent_id}) cannot be resolved by the plan: {reason}; it keeps holding")
            self.journal.event("blocked_unresolved", agent=agent_id, blocker=blocker, task=task_id, reason=reason)
        self.request_replan("blocked")

    def on_pad_blocked(self, agent_id: str, task_id: str, pad: str, reason: str, blocker: int, goal: Vec3 | None,
                       held: float) -> None:
        """A companion that cannot have a pad (ACW_BLOCKED with a pad reason): `pad_occupied`,
        it holds beside `pad` (or waits on the ground) while vehicle `blocker` has it;
        `no_free_pad`, in a battery emergency it waits landed — at its parking station or beside
        the pad — not charging, every pad it reaches taken. Either way the plan must give it a pad: the pad it found taken is no longer
        kept as its own (`_held_pad`) while the blocker stands on it, so the replan books its
        recharge on the pad free soonest — the same one later, if that is the soonest."""
        if agent_id not in self.registry.agents:
            return
        self.log("WARN", f"[padBlocked] ({agent_id}) {pad or 'its pad'} taken by vehicle {blocker} "
                         f"({reason.replace('_', ' ')}, {held:.0f} s): replanning its recharge")
        self.journal.event("pad_blocked", agent=agent_id, task=task_id, pad=pad, reason=reason, blocker=blocker,
                           goal=list(goal) if goal is not None else None, held=round(held, 3))
        if pad in self.world.charging_pads:
            self.refused_pads[agent_id] = (pad, blocker)
        self.request_replan("pad_blocked")

    def _refused(self, a: Agent, pad: str) -> bool:
        """Whether `a` reported `pad` taken and the vehicle it named still stands on it."""
        got = self.refused_pads.get(a.id)
        if got is None or got[0] != pad:
            return False
        if self._pad_under(got[1]) == pad:
            return True
        del self.refused_pads[a.id]  # the pad is free again (or the report named nobody on it)
        return False

    def _unresolved(self, agent_id: str, task_id: str, blocker: int, goal: Vec3 | None, t: Telemetry | None,
                    at_point: bool) -> str:
        """Why withholding does not free a blocked agent ("" when it does: a waypoint of its
        inspection is withheld because of the blocker)."""
        if goal is None:
            return "the blocked point is not a position"
        if blocker == self.registry.agents[agent_id].sysid:
            return "the blocker named is the blocked vehicle itself"
        if not task_id:
            return "no task (a flight to a pad or a station): there is nothing to withhold"
        st = self.store.get(task_id)
        if st is None or st.state.final:
            entry = next((e for e in self.registry.agents[agent_id].queue or () if e.id == task_id), None)
            if entry is not None and entry.type is TaskType.RECHARGE:
                return "a pad cannot be withheld"
            return f"no unfinished task {task_id}"
        if st.task.type is TaskType.MONITOR:
            return "a monitoring slot cannot be withheld"
        if st.task.type is TaskType.DELIVER:
            return "a delivery cannot be withheld"
        if t is None or t.position is None or not airborne(t, self.now()):
            return f"vehicle {blocker} is not airborne"
        if not at_point:
            return f"vehicle {blocker} is not within the clearance of the blocked point"
        if not any(blocker in by for by in self.withheld.get(task_id, {}).values()):
            return (f"no waypoint of {task_id} still to do can be withheld for vehicle {blocker} "
                    "(none within its clearance, or only its own)")
        return ""

    def check_obstacles(self, *, replan: bool = True) -> bool:
        """Recompute the obstacles and the waypoints withheld for them (the main loop runs it
        every beacon period, a replan before its snapshot). Ends the blockages whose blocker
        left the point, landed or went silent. When the withheld set changed: journaled, and
        (`replan`) a replan requested, reason `obstacle` (more withheld) or `obstacle cleared`."""
        now = self.now()
        clearance = self.config.flight.clearance
        tel = self.registry.telemetry
        for b in list(self.blockages.values()):
            t = tel.get(b.blocker)
            if t is None or t.position is None or not airborne(t, now):
                why = "landed" if t is not None and t.position is not None and t.last_seen is not None \
                    and now - t.last_seen <= SEEN_WITHIN else "gone"
            elif not near(t.position, b.point, clearance):
                why = "left"
            else:
                continue
            del self.blockages[b.agent]
            self.journal.event("blockage_ended", agent=b.agent, blocker=b.blocker, task=b.task, reason=why)
        live = {a.sysid: a for a in self.registry.agents.values()}
        found = {o.sysid: o for o in companionless(tel.values(), live, now)}
        for b in self.blockages.values():
            o = found.get(b.blocker)
            pos = tel[b.blocker].position
            assert pos is not None  # checked above
            found[b.blocker] = (Obstacle(b.blocker, pos, "blocker", (b.agent,)) if o is None
                                else replace(o, blocks=o.blocks + (b.agent,)))
        self.obstacles = tuple(found[k] for k in sorted(found))
        withheld: dict[str, dict[Vec3, tuple[int, ...]]] = {}
        if self.obstacles:
            own = {sysid: {(e.id, w) for e in a.queue or () if e.type is TaskType.INSPECT
                           for w in (e.waypoints or e.task.waypoints)}
                   for sysid, a in live.items() if sysid in found}
            todo = [(st.id, _undone(st)) for st in self.store.tasks() if st.task.type is TaskType.INSPECT]
            withheld = withheld_waypoints(todo, self.obstacles, clearance, own)
        before = {(k, w) for k, ws in self.withheld.items() for w in ws}
        after = {(k, w) for k, ws in withheld.items() for w in ws}
        self.withheld = withheld
        if before == after:
            return False
        added, released = len(after - before), len(before - after)
        for tid, w in sorted(after - before):
            by = ", ".join(str(s) for s in withheld[tid][w])
            self.log("WARN", f"[obstacle] {tid}: waypoint ({_p(w)}) withheld: vehicle {by} is within the clearance")
        for tid, w in sorted(before - after):
            self.log("INFO", f"[obstacle] {tid}: waypoint ({_p(w)}) clear again")
        self.journal.event("waypoints_withheld", added=added, released=released,
                           withheld={k: [list(w) for w in ws] for k, ws in withheld.items()},
                           obstacles=[{"sysid": o.sysid, "cause": o.cause, "position": list(_rounded(o.position))}
                                      for o in self.obstacles])
        if replan:
            self.request_replan("obstacle" if added else "obstacle cleared")
        return True

    def near_workers(self, st: StoredTask) -> dict[Vec3, tuple[str, ...]]:
        """An inspection's waypoints still to do that are closer (3-D) than
        `flight.clear_human` to a worker where the GCS last knows them, each with the workers
        near it: no drone is sent there while they are (a worker who walks away gives them
        back: every move replans)."""
        if st.task.type is not TaskType.INSPECT:
            return {}
        limit = self.config.flight.clear_human
        out: dict[Vec3, tuple[str, ...]] = {}
        for w in _undone(st):
            who = tuple(h for h, pos in sorted(self.registry.humans.items()) if math.dist(w, pos) < limit)
            if who:
                out[w] = who
        return out

    def _planned_view(self, st: StoredTask) -> Task | None:
        """What the planner gets of a live task: its waypoints still to do minus those withheld
        for an obstacle or a worker; None when every one is withheld (the task waits, pending)."""
        task = st.remaining()
        if task.type is not TaskType.INSPECT:
            return task
        held = set(self.withheld.get(st.id, {})) | set(self.near_workers(st))
        if not held:
            return task
        left = tuple(w for w in task.waypoints if w not in held)
        return replace(task, waypoints=left) if left else None

    def _blocked_reason(self, st: StoredTask) -> str:
        by = sorted({s for ss in self.withheld.get(st.id, {}).values() for s in ss})
        workers = sorted({h for hs in self.near_workers(st).values() for h in hs})
        parts = []
        if by:
            parts.append(f"vehicle{'s' if len(by) > 1 else ''} {', '.join(map(str, by))}")
        if workers:
            parts.append(f"worker{'s' if len(workers) > 1 else ''} {', '.join(workers)} "
                         f"(closer than {self.config.flight.clear_human:g} m)")
        return "waypoints blocked by " + " and ".join(parts)

    def _journal_near_workers(self, live: Sequence[StoredTask]) -> None:
        """Journal (and log) when the waypoints held back for workers change."""
        now = {(st.id, w, who) for st in live for w, who in self.near_workers(st).items()}
        if now == self._near_workers_seen:
            return
        for tid, w, who in sorted(now - self._near_workers_seen):
            self.log("WARN", f"[worker] {tid}: waypoint ({_p(w)}) withheld: {', '.join(who)} closer than "
                             f"{self.config.flight.clear_human:g} m")
        self._near_workers_seen = now
        self.journal.event("waypoints_near_workers",
                           withheld=sorted([tid, list(w), list(who)] for tid, w, who in now))

    # -- delivery permission ----------------------------------------------------------

    def on_permission_request(self, agent_id: str, task_id: str) -> None:
        if agent_id not in self.registry.agents:
            return
        if self.permissions.get(agent_id, ("", 0.0))[0] == task_id:
            return  # a retry
        if (agent_id, task_id) in self.granted:
            # Already granted (the companion asks again: the grant was lost, or it restarted): answer at once.
            self.outbox.send_permission(self.registry.agents[agent_id], task_id)
            self.journal.event("permission_granted", agent=agent_id, id=task_id, auto=False, again=True)
            return
        self.permissions[agent_id] = (task_id, self.now())
        self.log("INFO", f"[deliverTool] ({agent_id}) {task_id} is waiting for the operator's permission "
                         f"(acw permit {agent_id})")
        self.journal.event("permission_requested", agent=agent_id, id=task_id)

    def permit(self, agent_id: str, task_id: str = "", *, auto: bool = False) -> Answer:
        """The operator's grant (or the auto-permit): only for a hand-over the agent asked for.

        A grant nobody asked for is refused with the reason and journaled
        (`permission_refused`), and changes nothing: a companion asks when it reaches the
        human, and `acw status` lists who is waiting. `task_id` (optional) must be the
        delivery the agent waits for."""
        agent = self.registry.agents.get(agent_id)
        if agent is None:
            return self._refuse_permit(agent_id, task_id, f"agent {agent_id!r} is not connected")
        req = self.permissions.get(agent_id)
        if req is None:
            return self._refuse_permit(agent_id, task_id, f"{agent_id} has not asked for permission: "
                                                          "no tool hand-over is waiting")
        if task_id and task_id != req[0]:
            return self._refuse_permit(agent_id, task_id, f"{agent_id} is waiting for permission for {req[0]}, "
                                                          f"not {task_id}")
        del self.permissions[agent_id]
        task_id = req[0]
        self.outbox.send_permission(agent, task_id)
        self.granted.add((agent_id, task_id))
        self.log("INFO", f"[deliverTool] ({agent_id}) permission granted for {task_id}{' (auto)' if auto else ''}")
        self.journal.event("permission_granted", agent=agent_id, id=task_id, auto=auto)
        return Answer(IntakeResult.ACCEPTED, f"permission sent to {agent_id} for {task_id}")

    def _refuse_permit(self, agent_id: str, task_id: str, reason: str) -> Answer:
        self.log("WARN", f"[deliverTool] permission for {agent_id} refused: {reason}")
        self.journal.event("permission_refused", agent=agent_id, id=task_id, reason=reason)
        return Answer(IntakeResult.REJECTED, reason)

    def check_permissions(self) -> None:
        if self.auto_permit_after is None:
            return
        now = self.now()
        for aid, (_, t0) in list(self.permissions.items()):
            if now - t0 >= self.auto_permit_after:
                self.permit(aid, auto=True)

    # -- mission over (Codes 5.9, 5.23) -------------------------------------------------

    def set_mission_over(self) -> Answer:
        if not self.mission_over:
            self.mission_over = True
            self.store.set_meta("mission_over", "1")
            self.log("INFO", "[Planner] Mission Over. Waiting for the agents to finish")
            self.journal.event("mission_over", agents=[a.id for a in self.registry.connected()])
        self.outbox.send_mission_over()
        return Answer(IntakeResult.ACCEPTED, f"mission over: waiting for {len(self.registry.agents)} agents")

    def check_end(self) -> bool:
        """Code 4.1 step 6: once the mission is over and every agent is gone, end."""
        if self.mission_over and not self.registry.agents and not self.ended:
            self.ended = True
            with self.store.transaction():
                for st in self.store.tasks():
                    self.store.set_state(st.id, TaskState.CANCELLED, "mission over")
                self.store.set_meta("mission_over", "ended")
                self.journal.event("gcs_exit", code=0)
            self.log("INFO", "[main] Ending...")
        return self.ended

    def tick(self) -> None:
        """The main loop's once-per-beacon work (Code 4.1 step 5.1)."""
        self.check_timeouts()
        if not self.mission_over:
            self.check_energy()
            self.check_permissions()
            self.check_obstacles()
        self.check_end()

    # -- planning (Code 4.7) ------------------------------------------------------------

    def request_replan(self, reason: str) -> None:
        first = not self._replan_reasons
        self._replan_reasons.append(reason)
        if first:
            self.on_flush_needed()

    def flush(self) -> Plan | None:
        if not self._replan_reasons:
            return None
        reasons, self._replan_reasons = self._replan_reasons, []
        if self.mission_over:
            return None
        return self.replan(reasons)

    def replan(self, reasons: Sequence[str] = ("manual",)) -> Plan | None:
        agents = self.registry.connected()
        live = self.store.tasks()
        if not agents:
            self.log("WARN", f"[performTaskAllocation] No Agents connected yet. {len(live)} pending tasks")
            self.journal.event("plan", reasons=list(reasons), version=self.plan_version, changed=[], queues={},
                               pending={t.id: "no agents connected" for t in live}, no_agents=True)
            with self.store.transaction():
                self.store.set_assignment({t.id: (TaskState.PENDING, (), "no agents connected") for t in live})
            return None
        t0 = time.perf_counter()
        self.check_obstacles(replan=False)  # plan around what is in the air now
        self._journal_near_workers(live)
        plan = self.planner(self.snapshot(agents, live), self.policy)
        pending = dict(plan.pending)  # task id -> reason
        pending.update({t.id: self._blocked_reason(t) for t in live if self._planned_view(t) is None})
        self.replans += 1
        changed: list[Agent] = []
        for a in agents:
            q = tuple(plan.queues.get(a.id, ()))
            if a.queue is None or q != a.queue:
                a.queue = q
                a.queue_version = self.store.next_counter("queue_version")
                changed.append(a)
        holders: dict[str, list[str]] = {}
        running: set[str] = set()
        for a in agents:
            for i, e in enumerate(a.queue or ()):
                holders.setdefault(e.id, []).append(a.id)
                if i == 0:
                    running.add(e.id)
        states = {}
        for t in live:
            if t.id in holders:
                states[t.id] = (TaskState.RUNNING if t.id in running else TaskState.ASSIGNED, tuple(holders[t.id]), "")
            else:
                states[t.id] = (TaskState.PENDING, (), pending.get(t.id, "not allocated"))
        if changed:
            self.plan_version = self.store.next_counter("plan_version")
        queues = {a.id: [e.id for e in a.queue or ()] for a in agents}
        ms = (time.perf_counter() - t0) * 1000
        with self.store.transaction():
            self.store.set_assignment(states)
            self.store.save_plan(self.plan_version, {
                "queues": {a.id: [e.to_dict() for e in a.queue or ()] for a in agents},
                "versions": {a.id: a.queue_version for a in agents},
                "pending": pending, "objective": plan.objective,
                "timeline": [timeline_step(s).to_dict() for s in plan.timeline],
            })
            self.store.set_meta("plan_version", self.plan_version)
            self.journal.event("plan", reasons=list(reasons), version=self.plan_version,
                               changed=[a.id for a in changed], queues=queues,
                               pending=dict(pending), objective=plan.objective,
                               ms=round(ms, 3))
        self.last_plan = plan
        self.last_plan_time = self.now()
        for line in allocation_lines([(a.id, a.type, a.queue or ()) for a in agents]):
            self.log("INFO", line)
        for a in changed:
            sent = self._sent.setdefault(a.id, {})
            sent[a.queue_version] = a.queue or ()
            for old in sorted(sent)[:-SENT_HISTORY]:
                del sent[old]
            self.sent_queues += 1
            self.journal.event("queue_sent", id=a.id, version=a.queue_version, queue=queues[a.id])
            self.outbox.send_queue(a, a.queue_version, a.queue or ())
        return plan

    # -- status --------------------------------------------------------------------------

    def status(self) -> dict[str, Any]:
        """The `acw status --json` document (docs/gcs.md) as JSON-ready data."""
        return self.status_document().to_dict()

    def status_document(self) -> StatusDocument:
        """The status document, typed (acw/status.py); the server adds the link counters."""
        now = self.now()
        connected = {a.id: a for a in self.registry.connected()}
        fleet_ids = list(self.registry.fleet_ids())
        ids = fleet_ids + [i for i in connected if i not in set(fleet_ids)]
        types = {v.id: v.type for v in self.fleet.vehicles} if self.fleet else {}
        sysids = {v.id: v.sysid for v in self.fleet.vehicles} if self.fleet else {}
        agents_out = []
        for aid in ids:
            a = connected.get(aid)
            sysid = a.sysid if a else sysids.get(aid, 0)
            t = self.registry.telemetry.get(sysid)
            agents_out.append(AgentStatus(
                id=aid,
                type=a.type if a else types.get(aid, AcwType.SAFETY),
                connected=a is not None,
                sysid=sysid,
                battery=round(t.battery, 4) if t and t.battery is not None else None,
                battery_enough=a.battery_enough if a else None,
                queue=tuple(e.id for e in (a.queue or ())) if a else (),
                queue_version=a.queue_version if a else 0,
                held_version=a.acked_version if a else 0,
                position=_rounded(t.position) if t and t.position else None,
                landed_state=t.landed if t else 0,
                armed=t.armed if t else False,
                mode=t.mode if t else None,
                telemetry_age=round(now - t.last_seen, 3) if t and t.last_seen is not None else None,
                holding=a.holding if a else "",
                last_beacon_age=round(now - a.last_beacon, 3) if a else None,
                drain_ratio=round(t.drain_ratio, 3) if t else 1.0,
                permission_waiting=self.permissions.get(aid, ("",))[0] if a else "",
                bt=a.bt if a else None,
                autopilot_link=a.autopilot_link if a else "ok",
            ))
        tasks_out = tuple(self._task_status(st) for st in self.store.tasks(live_only=False))
        last = self.last_plan
        return StatusDocument(
            gcs=GcsInfo(self.policy, self.plan_version, self.mission_over, round(now, 3), self.replans,
                        self.sent_queues),
            agents=tuple(agents_out),
            tasks=tasks_out,
            humans=dict(self.registry.humans),
            permissions=tuple(PermissionWait(k, v[0]) for k, v in self.permissions.items()),
            plan=PlanSummary() if last is None else PlanSummary(
                self.last_plan_time, last.objective, tuple(timeline_step(s) for s in last.timeline),
                dict(last.pending)),
            obstacles=tuple(self._obstacle_status(o) for o in self.obstacles),
        )

    @staticmethod
    def _task_status(st: StoredTask) -> TaskStatus:
        done: tuple[Vec3, ...] = ()
        if st.task.type is TaskType.INSPECT:
            imaged = set(st.done)
            done = tuple(w for w in st.task.waypoints if w in imaged)
        return TaskStatus(st.id, st.task.type, st.state, tuple(st.agents), st.arrival, st.reason, st.task.to_dict(),
                          len(st.task.waypoints) if st.task.type is TaskType.INSPECT else 0, len(done), done)

    def _obstacle_status(self, o: Obstacle) -> ObstacleStatus:
        withheld = {tid: tuple(w for w, by in ws.items() if o.sysid in by) for tid, ws in self.withheld.items()}
        return ObstacleStatus(o.sysid, _rounded(o.position), o.cause, o.blocks,
                              {k: v for k, v in withheld.items() if v})


def _rounded(p: Vec3) -> Vec3:
    return (round(p[0], 3), round(p[1], 3), round(p[2], 3))


def _finite(p: Sequence[float] | None) -> list[float] | None:
    """A position as a rounded [x, y, z], None when unknown (None, NaN)."""
    if p is None or len(p) != 3 or not all(math.isfinite(c) for c in p):
        return None
    return [round(float(c), 3) for c in p]


def _p(p: Sequence[float]) -> str:
    return ", ".join(f"{c:g}" for c in p)


def _undone(st: StoredTask) -> tuple[Vec3, ...]:
    """An inspection's waypoints not reported done yet."""
    done = set(st.done)
    return tuple(w for w in st.task.waypoints if w not in done)


def nearest_waypoint(waypoints: Sequence[Vec3], p: Sequence[float], within: float) -> Vec3 | None:
    """The waypoint nearest to `p` if closer than `within` (metres); None otherwise, and for a
    point that is not three finite numbers."""
    if len(p) != 3 or not all(math.isfinite(c) for c in p):
        return None
    best = min(waypoints, key=lambda w: math.dist(w, p), default=None)
    return best if best is not None and math.dist(best, p) <= within else None
