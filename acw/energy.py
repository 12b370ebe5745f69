"""The battery model shared by planner, companion and stub (thesis §3.2, docs/design.md §4).

Battery levels are fractions of a full battery (0..1). The stub simulates exactly this
model by default (its SIM_BAT_* parameters start from these numbers), the planner uses it
to check a queue is feasible, and the companion uses it for "is battery enough": so all
three agree on what a task costs. `DrainEstimator` learns a vehicle's real drain from
telemetry (the thesis's future work) and yields a corrected model.

Pure: no clocks, no I/O.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from acw.formations import slot_position
from acw.geometry import Vec3, distance
from acw.tasks import Assignment, TaskType
from acw.world import World

_LEG_MEMO = 1 << 15  # legs memoised per model before the memo starts over
# The companion's "battery at hundred percent" (IsBatteryFull), with a margin for the model:
# idle time charges to it, and with shared pads a vehicle idle on a pad leaves it there.
FULL_LEVEL = 0.99


@dataclass(frozen=True)
class EnergyModel:
    hover_per_s: float = 0.001  # drained per sim second in the air (1000 s of hover)
    per_metre: float = 0.0005  # extra drain per metre flown
    per_kg_s: float = 0.0004  # extra drain per second in the air per kg carried
    charge_per_s: float = 0.01  # gained per second landed and disarmed on a pad
    reserve: float = 0.15  # never planned below this level
    cruise_speed: float = 2.0  # m/s horizontal, the stub's default speed limit
    climb_speed: float = 1.0  # m/s vertical
    work_time: float = 10.0  # a faked low-level controller (take image, pick, deliver)
    monitor_horizon: float = 60.0  # monitoring never ends: budget this much of it
    # Altitude-layered transit (acw.config.FlightLayers sets these; None: straight lines).
    # A leg longer than transit_direct_within horizontally climbs or descends to the
    # vehicle's layer, cruises there and descends or climbs to the target; the model does
    # not know which layer, so it budgets the worst one (lowest or highest).
    transit_low: float | None = None
    transit_high: float | None = None
    transit_direct_within: float = 1.0

    def check(self) -> None:
        if self.cruise_speed <= 0 or self.climb_speed <= 0:
            raise ValueError("cruise_speed and climb_speed must be > 0")
        if self.charge_per_s <= 0:
            raise ValueError("charge_per_s must be > 0")
        if not 0 <= self.reserve < 1:
            raise ValueError("reserve must be in [0, 1)")

    def __post_init__(self) -> None:
        # Memo of the pure leg functions below (the planner asks for the same legs many times
        # per replan). Not a field: equality, hashing, repr and replace() ignore it; bounded.
        object.__setattr__(self, "_legs", {})

    # -- primitives ---------------------------------------------------------------

    def layered(self, a: Vec3, b: Vec3) -> bool:
        """Whether a → b is flown through a transit layer (climb, cruise, descend)."""
        return (self.transit_low is not None and self.transit_high is not None
                and math.hypot(b[0] - a[0], b[1] - a[1]) > self.transit_direct_within)

    def _layer_climb(self, z: float) -> float:
        """Worst vertical distance between z and any transit layer."""
        return max(abs(self.transit_low - z), abs(self.transit_high - z))  # type: ignore[operator]

    def _leg(self, a: Vec3, b: Vec3) -> tuple[float, float]:
        """(path length, flight time) of a → b, memoised (unhashable points: computed)."""
        key = (a, b)
        legs = self._legs  # type: ignore[attr-defined]
        try:
            hit: tuple[float, float] | None = legs.get(key)
        except TypeError:
            return self._leg_uncached(a, b)
        if hit is None:
            hit = self._leg_uncached(a, b)
            if len(legs) >= _LEG_MEMO:
                legs.clear()
            legs[key] = hit
        return hit

    def _leg_uncached(self, a: Vec3, b: Vec3) -> tuple[float, float]:
        horiz = math.hypot(b[0] - a[0], b[1] - a[1])
        low, high = self.transit_low, self.transit_high
        if low is not None and high is not None and horiz > self.transit_direct_within:
            za, zb = a[2], b[2]
            ca = max(abs(low - za), abs(high - za))
            cb = max(abs(low - zb), abs(high - zb))
            return ca + horiz + cb, horiz / self.cruise_speed + (ca + cb) / self.climb_speed
        vert = abs(b[2] - a[2])
        return distance(a, b), max(horiz / self.cruise_speed, vert / self.climb_speed)

    def path_length(self, a: Vec3, b: Vec3) -> float:
        """Metres flown a → b: straight, or vertical + horizontal + vertical when layered."""
        return self._leg(a, b)[0]

    def flight_time(self, a: Vec3, b: Vec3) -> float:
        # The memo looked up here rather than through _leg: the planner asks this some 500
        # times per replan, nearly always a hit, and a call less is a tenth of its cost.
        try:
            hit = self._legs.get((a, b))  # type: ignore[attr-defined]
        except TypeError:
            return self._leg_uncached(a, b)[1]
        return (hit if hit is not None else self._leg(a, b))[1]

    def flight_times(self, a: Vec3, points: Sequence[Vec3]) -> list[float]:
        """[flight_time(a, p) for p in points], in one call: the planner asks for whole rows
        (from an agent to every waypoint of an inspection), ~300 legs per replan."""
        legs = self._legs  # type: ignore[attr-defined]
        out = []
        try:
            for p in points:
                hit = legs.get((a, p))
                out.append((hit if hit is not None else self._leg(a, p))[1])
        except TypeError:  # unhashable points: computed
            return [self._leg_uncached(a, p)[1] for p in points]
        return out

    def flight_time_row(self, a: Vec3, points: np.ndarray) -> list[float]:
        """The flight time from `a` to each row of `points` (an N x 3 array), vectorised: the
        formula of _leg_uncached, without the memo. Rows of an inspection's waypoints are asked
        for from every new cursor (a long inspection's ranking and splits); equal to
        flight_time() within a rounding (numpy's hypot), so only estimates and splits use it,
        never the battery checks."""
        dx, dy, z = points[:, 0] - a[0], points[:, 1] - a[1], points[:, 2]
        horiz = np.hypot(dx, dy)
        direct = np.maximum(horiz / self.cruise_speed, np.abs(z - a[2]) / self.climb_speed)
        low, high = self.transit_low, self.transit_high
        if low is None or high is None:
            return [float(t) for t in direct]
        climb_a = max(abs(low - a[2]), abs(high - a[2]))
        climb_b = np.maximum(np.abs(low - z), np.abs(high - z))
        layered = horiz / self.cruise_speed + (climb_a + climb_b) / self.climb_speed
        out: list[float] = np.where(horiz > self.transit_direct_within, layered, direct).tolist()
        return out

    def hover(self, seconds: float, payload_kg: float = 0.0) -> float:
        return seconds * (self.hover_per_s + self.per_kg_s * payload_kg)

    def flight(self, a: Vec3, b: Vec3, payload_kg: float = 0.0) -> tuple[float, float]:
        """(energy, seconds) to fly from a to b (straight, or through the transit layers)."""
        length, t = self._leg(a, b)
        return self.per_metre * length + t * (self.hover_per_s + self.per_kg_s * payload_kg), t

    def charge_time(self, level: float, target: float) -> float:
        return max(0.0, target - level) / self.charge_per_s

    def scaled(self, factor: float) -> EnergyModel:
        """The same model with every drain multiplied by `factor` (learned correction)."""
        return replace(
            self,
            hover_per_s=self.hover_per_s * factor,
            per_metre=self.per_metre * factor,
            per_kg_s=self.per_kg_s * factor,
        )


@dataclass(frozen=True)
class Estimate:
    """What executing one queue entry costs, from a start point."""

    energy: float  # negative for a recharge
    duration: float
    end: Vec3
    holding: str = ""  # tool held at the end


def _route(model: EnergyModel, start: Vec3, points: Iterable[Vec3], payload: float = 0.0) -> tuple[float, float, Vec3]:
    e = t = 0.0
    here = start
    for p in points:
        de, dt = model.flight(here, p, payload)
        e, t, here = e + de, t + dt, p
    return e, t, here


def estimate(
    model: EnergyModel,
    entry: Assignment,
    start: Vec3,
    world: World,
    *,
    holding: str = "",
    battery: float = 1.0,
    humans: dict[str, Vec3] | None = None,
) -> Estimate:
    """Energy and time of one queue entry, starting at `start` holding tool `holding`.

    Follows the companion's trees (docs/design.md §5): inspections visit the assigned waypoints
    in order with one image each; deliveries drop a foreign tool, pick the tool, fly
    to the human and hand it over; monitoring flies to the slot and holds it for the
    horizon; recharges fly to the pad, land and charge to the target.
    """
    humans = humans if humans is not None else world.humans
    task = entry.task
    payload = world.tools[holding].mass if holding in world.tools else 0.0
    if task.type is TaskType.INSPECT:
        wps = entry.waypoints or task.waypoints
        e = t = 0.0
        here = start
        # model.flight and model.hover written out (the same arithmetic): a long inspection's
        # estimate is one leg per waypoint, and the planner makes ~35 estimates per replan.
        rate, per_metre, leg = model.hover_per_s + model.per_kg_s * payload, model.per_metre, model._leg
        work_t = model.work_time
        work_e = work_t * rate
        for w in wps:
            length, dt = leg(here, w)
            e += per_metre * length + dt * rate + work_e
            t += dt + work_t
            here = w
        return Estimate(e, t, here, holding)
    if task.type is TaskType.MONITOR:
        human = humans[task.human]
        count = max(1, len(entry.agents) or task.number)
        slot = slot_position(human, entry.formation or "line", count, entry.slot, task.distance)
        e, t = model.flight(start, slot, payload)
        return Estimate(e + model.hover(model.monitor_horizon, payload), t + model.monitor_horizon, slot, holding)
    if task.type is TaskType.DELIVER:
        e = t = 0.0
        here = start
        if holding and holding != task.tool:  # DropToolTree: return the foreign tool first
            de, dt, here = _route(model, here, [world.tool_position(holding)], payload)
            e, t = e + de + model.hover(model.work_time, payload), t + dt + model.work_time
            payload = 0.0
        if holding != task.tool:
            de, dt, here = _route(model, here, [world.tool_position(task.tool)], 0.0)
            e, t = e + de + model.hover(model.work_time), t + dt + model.work_time
        payload = world.tools[task.tool].mass
        de, dt, here = _route(model, here, [humans[task.human]], payload)
        e, t = e + de + model.hover(model.work_time, payload), t + dt + model.work_time
        return Estimate(e, t, here, "")
    # Recharge: fly (with whatever is held), land, charge to the target.
    pad = world.charging_pads[task.pad]
    e, t = model.flight(start, pad, payload)
    level_on_pad = battery - e
    charge = model.charge_time(level_on_pad, task.target_level)
    return Estimate(e - max(0.0, task.target_level - level_on_pad), t + charge, pad, holding)


def trip_to_pad(model: EnergyModel, start: Vec3, pad: Vec3, payload_kg: float = 0.0) -> float:
    return model.flight(start, pad, payload_kg)[0]


def nearest_pad(world: World, start: Vec3, free: Iterable[str] | None = None) -> tuple[str, Vec3] | None:
    """The nearest charging pad among `free` (all pads when None); None if there is none."""
    names = list(world.charging_pads) if free is None else [p for p in free if p in world.charging_pads]
    if not names:
        return None
    best = min(names, key=lambda n: (distance(start, world.charging_pads[n]), n))
    return best, world.charging_pads[best]


def queue_levels(
    model: EnergyModel,
    queue: Sequence[Assignment],
    start: Vec3,
    battery: float,
    world: World,
    *,
    holding: str = "",
    humans: dict[str, Vec3] | None = None,
) -> list[tuple[Estimate, float]]:
    """Each entry's estimate and the battery level after it, in queue order."""
    out = []
    here, level = start, battery
    for entry in queue:
        est = estimate(model, entry, here, world, holding=holding, battery=level, humans=humans)
        level -= est.energy
        out.append((est, level))
        here, holding = est.end, est.holding
    return out


def battery_enough(
    model: EnergyModel,
    entry: Assignment | None,
    start: Vec3,
    battery: float,
    world: World,
    *,
    holding: str = "",
    free_pads: Iterable[str] | None = None,
    humans: dict[str, Vec3] | None = None,
) -> bool:
    """The companion's check (thesis §4.3.1): can it finish `entry` and still reach a pad
    with the reserve left? With no entry, only the trip to the pad counts."""
    here, held = start, holding
    need = 0.0
    if entry is not None:
        if entry.type is TaskType.RECHARGE:
            pad = world.charging_pads[entry.task.pad]
            payload = world.tools[held].mass if held in world.tools else 0.0
            return battery - trip_to_pad(model, here, pad, payload) >= 0.0
        est = estimate(model, entry, here, world, holding=held, battery=battery, humans=humans)
        need, here, held = est.energy, est.end, est.holding
    found = nearest_pad(world, here, free_pads)
    if found is None:
        return False
    payload = world.tools[held].mass if held in world.tools else 0.0
    return battery - need - trip_to_pad(model, here, found[1], payload) >= model.reserve


class DrainEstimator:
    """Learns how much faster (or slower) a vehicle really drains than the model says.

    Fed with (predicted drain, observed drain) pairs over in-air intervals, it keeps an
    exponentially weighted ratio; `model()` returns the configured model scaled by it.
    Pure: the caller supplies the numbers from telemetry.

    Why the jump test and the clamp: a battery can change for reasons no drain explains
    (the stub's faker setting 100 % → 18 % in flight, a swapped or recalibrated pack, a
    rise while airborne). Learned as consumption, one such step made the GCS believe a
    vehicle drains several times faster and leave deliveries pending for good. So an
    interval whose drop exceeds `jump_factor` × the predicted drain plus one telemetry
    quantum (whole percents: a single 1 % step over a short interval is normal), or whose
    level rose by more than a quantum, discards the window being accumulated instead of
    learning it; and the ratio stays within [`min_ratio`, `max_ratio`] whatever the samples
    say.
    """

    def __init__(self, base: EnergyModel, smoothing: float = 0.2, min_drain: float = 0.002, *,
                 jump_factor: float = 10.0, quantum: float = 0.01,
                 min_ratio: float = 0.5, max_ratio: float = 4.0) -> None:
        self.base = base
        self.smoothing = smoothing
        self.min_drain = min_drain  # ignore intervals too short to measure
        self.jump_factor = jump_factor  # above max_ratio: a fast but real drain is still learned
        self.quantum = quantum  # telemetry resolution (BATTERY_STATUS: whole percents)
        self.min_ratio, self.max_ratio = min_ratio, max_ratio
        self.ratio = 1.0
        self.jumps = 0  # intervals discarded as jumps (diagnostics)
        self._pred = 0.0
        self._obs = 0.0

    def is_jump(self, predicted: float, observed: float) -> bool:
        """A level change no plausible drain explains: a rise beyond one quantum (a smaller
        one is telemetry jitter, kept so it cancels the next drop), or a drop far above the model."""
        return observed < -self.quantum or observed > self.jump_factor * max(predicted, 0.0) + self.quantum

    def reset_window(self) -> None:
        """Forget the interval being accumulated (the ratio learned so far stays)."""
        self._pred = self._obs = 0.0

    def observe(self, predicted: float, observed: float) -> bool:
        """Accumulate one interval; once enough drain is seen, update the ratio.

        Returns False when the interval was a jump (the window was reset, nothing learned)."""
        if self.is_jump(predicted, observed):
            self.jumps += 1
            self.reset_window()
            return False
        if predicted <= 0:
            return True
        self._pred += predicted
        self._obs += observed
        if self._pred >= self.min_drain:
            sample = self._obs / self._pred
            ratio = (1 - self.smoothing) * self.ratio + self.smoothing * sample
            self.ratio = min(self.max_ratio, max(self.min_ratio, ratio))
            self.reset_window()
        return True

    def model(self) -> EnergyModel:
        return self.base.scaled(self.ratio)
