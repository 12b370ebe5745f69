"""Who is out there: connected agents (Code 4.3, 4.6), vehicle telemetry, human targets.

Why a module of its own: the service decides *when* to replan; this only keeps the
facts the planner's snapshot is built from, fed by beacons and autopilot telemetry,
and says which agents are new or lost. No sockets, no clocks: callers pass `now`.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from acw.config import Fleet
from acw.energy import DrainEstimator, EnergyModel
from acw.geometry import Vec3, distance
from acw.status import BtStatus
from acw.tasks import AcwType, Assignment
from acw.world import World

UNKNOWN_QUEUE: tuple[Assignment, ...] | None = None  # a new connection: what it holds is unknown
# Learn the drain over windows of at least 3 % of predicted use: BATTERY_STATUS reports whole
# percents (PX4 and the stub), so shorter windows would turn quantisation into "drift".
DRAIN_WINDOW = 0.03


@dataclass
class Telemetry:
    """The latest autopilot state of one vehicle (sysid), from the stub or a real PX4."""

    sysid: int
    position: Vec3 | None = None  # local ENU metres from the world origin
    battery: float | None = None  # 0..1
    landed: int = 0  # MAV_LANDED_STATE (0 undefined, 1 on ground, 2 in air, 3 takeoff, 4 landing)
    armed: bool = False
    mode: str | None = None  # PX4 flight mode name from HEARTBEAT.custom_mode (acw.px4)
    last_seen: float | None = None  # sim time of the last autopilot message of any kind
    has_global: bool = False  # GLOBAL_POSITION_INT seen: LOCAL_POSITION_NED is then ignored
    drain: DrainEstimator | None = None
    _sample: tuple[float, Vec3, float] | None = None  # (t, pos, battery) of the last drain sample

    @property
    def in_air(self) -> bool:
        return self.landed in (2, 3, 4)

    def learn(self, now: float, model: EnergyModel) -> bool:
        """Feed the drain estimator with the interval since the last sample (in the air only).

        Returns False when the interval was a jump no drain explains (a faker's set level,
        a rise while airborne): the estimator then resets its window instead of learning it."""
        if self.position is None or self.battery is None:
            return True
        if self.drain is None:
            self.drain = DrainEstimator(model, min_drain=DRAIN_WINDOW)
        prev = self._sample
        self._sample = (now, self.position, self.battery)
        if prev is None or not self.in_air:
            return True
        t0, p0, b0 = prev
        dt = now - t0
        if dt <= 0:  # clock jump or a repeated sample: not a drain interval
            return True
        predicted = model.hover(dt) + model.per_metre * distance(p0, self.position)
        return self.drain.observe(predicted, b0 - self.battery)

    @property
    def drain_ratio(self) -> float:
        return self.drain.ratio if self.drain else 1.0


@dataclass
class Agent:
    """One connected companion. A returning agent is a new Agent (Code 5.22)."""

    id: str
    type: AcwType
    sysid: int
    compid: int
    connected_at: float
    last_beacon: float
    battery_enough: bool = True
    holding: str = ""
    held_version: int = 0  # queue version the companion says it holds
    # What the GCS last decided this agent must hold (None until the first plan for it).
    queue: tuple[Assignment, ...] | None = UNKNOWN_QUEUE
    queue_version: int = 0  # version of `queue` as sent
    acked_version: int = 0  # last version the companion acknowledged as held whole
    bt: BtStatus | None = None  # last BT status (dashboard); None: none received
    session: int | None = None  # random per companion start (beacon): a change = a restart
    current_task: str = ""  # what the companion says it is doing (beacon)
    state: int = 0  # ACW_AGENT_STATE from the beacon
    # The companion's link to its autopilot (beacon; acw.status.AUTOPILOT_LINK_STATES): "ok", or
    # why the companion cannot fly its vehicle ("lost", "telemetry_frozen", "failed").
    autopilot_link: str = "ok"


class Registry:
    def __init__(self, world: World, fleet: Fleet | None = None, energy: EnergyModel | None = None) -> None:
        self.world = world
        self.fleet = fleet
        self.energy = energy or EnergyModel()
        self.agents: dict[str, Agent] = {}
        self.telemetry: dict[int, Telemetry] = {}
        self.humans: dict[str, Vec3] = dict(world.humans)

    # -- agents (Code 4.3, 4.6) -------------------------------------------------------

    def beacon(self, agent_id: str, atype: AcwType, sysid: int, compid: int, now: float, *,
               battery_enough: bool = True, held_version: int = 0, holding: str = "",
               session: int | None = None, current_task: str = "", state: int = 0) -> tuple[Agent, bool]:
        """Register a new agent or refresh a known one; returns (agent, is_new).

        A companion that restarted (new session) before its time-out is a new connection
        too: what it held died with it (Code 5.22)."""
        a = self.agents.get(agent_id)
        if a is None or a.sysid != sysid or (session is not None and a.session not in (None, session)):
            a = Agent(agent_id, atype, sysid, compid, now, now, battery_enough, holding, held_version,
                      session=session, current_task=current_task, state=state)
            self.agents[agent_id] = a
            return a, True
        a.last_beacon = now
        a.held_version = held_version
        a.holding = holding
        a.session = session
        a.current_task = current_task
        a.state = state
        return a, False

    @staticmethod
    def autopilot_link(agent: Agent, state: str) -> str | None:
        """Record the beacon's autopilot-link state; the previous state if it changed, else None
        (so the caller journals changes, not every beacon)."""
        was = agent.autopilot_link
        if state == was:
            return None
        agent.autopilot_link = state
        return was

    def timed_out(self, now: float, timeout: float) -> list[Agent]:
        """Code 4.6: remove (and return) every agent silent for longer than `timeout`."""
        lost = [a for a in self.agents.values() if now - a.last_beacon > timeout]
        for a in lost:
            del self.agents[a.id]
        return lost

    def by_sysid(self, sysid: int) -> Agent | None:
        for a in self.agents.values():
            if a.sysid == sysid:
                return a
        return None

    def connected(self) -> list[Agent]:
        return sorted(self.agents.values(), key=_agent_order)

    # -- vehicles ------------------------------------------------------------------

    def vehicle(self, sysid: int) -> Telemetry:
        t = self.telemetry.get(sysid)
        if t is None:
            t = self.telemetry[sysid] = Telemetry(sysid)
        return t

    def position(self, agent: Agent) -> Vec3:
        """Telemetry position, else the fleet's start place, else the first pad."""
        t = self.telemetry.get(agent.sysid)
        if t and t.position is not None:
            return t.position
        if self.fleet:
            for v in self.fleet.vehicles:
                if v.id == agent.id:
                    return v.start
        return next(iter(self.world.charging_pads.values()))

    def battery(self, agent: Agent) -> float:
        t = self.telemetry.get(agent.sysid)
        return t.battery if t and t.battery is not None else 1.0

    def learned_model(self, agent: Agent) -> EnergyModel:
        t = self.telemetry.get(agent.sysid)
        return t.drain.model() if t and t.drain else self.energy

    # -- humans --------------------------------------------------------------------

    def move_human(self, hid: str, pos: Vec3) -> None:
        if hid not in self.humans:
            raise KeyError(hid)
        self.humans[hid] = pos

    def load_humans(self, saved: dict[str, Vec3]) -> None:
        for hid, pos in saved.items():
            if hid in self.humans:
                self.humans[hid] = pos

    def fleet_ids(self) -> Iterable[str]:
        return self.fleet.ids() if self.fleet else ()


def _agent_order(a: Agent) -> tuple:
    """uav_2 before uav_10: numeric suffixes sort as numbers."""
    head, _, tail = a.id.rpartition("_")
    return (head, int(tail), a.id) if tail.isdigit() else (a.id, 0, a.id)
