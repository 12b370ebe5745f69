"""Configuration: YAML files validated into typed, frozen objects at load time.

Three files describe a run (docs/design.md §6): `world.yaml` (origin, pads, stations, tools,
humans, towers), `fleet.yaml` (the vehicles, their types and ports) and `planner.yaml`
(energy model, cost weights, protocol timings). Every error names the file, the key and
the problem, e.g. ``config/world.yaml: humans.human_target_1: expected [x, y, z], got 'a'``.

This module parses and loads; the scene it builds is the domain model of acw.world.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from acw import paths
from acw.energy import EnergyModel
from acw.geometry import GeoOrigin, Vec3
from acw.separation import Clearance
from acw.tasks import MAX_ID_LEN, AcwType
from acw.world import Tool, Tower, World

if TYPE_CHECKING:
    from _typeshed import DataclassInstance


class ConfigError(ValueError):
    """A configuration file is unreadable or invalid; the message names file, key, problem."""

    def __init__(self, file: str | Path, key: str, problem: str) -> None:
        self.file, self.key, self.problem = str(file), key, problem
        where = f"{self.file}: {key}: " if key else f"{self.file}: "
        super().__init__(where + problem)


class _Reader:
    """Walks a parsed YAML mapping, remembering the key path for error messages."""

    def __init__(self, file: str | Path, data: Any, key: str = "") -> None:
        self.file, self.data, self.key = file, data, key

    def fail(self, problem: str, key: str | None = None) -> ConfigError:
        return ConfigError(self.file, self.key if key is None else key, problem)

    def sub(self, name: str) -> str:
        return f"{self.key}.{name}" if self.key else name

    def mapping(self) -> dict[str, Any]:
        if not isinstance(self.data, dict):
            raise self.fail(f"expected a mapping, got {type(self.data).__name__}")
        return self.data

    def child(self, name: str, default: Any = ..., *, required: bool = False) -> _Reader:
        m = self.mapping()
        if name not in m:
            if required or default is ...:
                raise self.fail("missing key", self.sub(name))
            return _Reader(self.file, default, self.sub(name))
        return _Reader(self.file, m[name], self.sub(name))

    def no_extra(self, allowed: Iterable[str], hint: Mapping[str, str] | None = None) -> None:
        """Refuse keys not in `allowed`; `hint`: what to say of a key that moved."""
        extra = sorted(set(self.mapping()) - set(allowed))
        if extra:
            moved = (hint or {}).get(str(extra[0]))
            problem = f"unknown key: {moved}" if moved else f"unknown key (allowed: {', '.join(sorted(allowed))})"
            raise self.fail(problem, self.sub(str(extra[0])))

    def number(self, *, min: float | None = None, max: float | None = None, strict_min: bool = False) -> float:
        v = self.data
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.fail(f"expected a finite number, got {v!r}")
        if min is not None and (v <= min if strict_min else v < min):
            raise self.fail(f"must be {'>' if strict_min else '>='} {min}, got {v}")
        if max is not None and v > max:
            raise self.fail(f"must be <= {max}, got {v}")
        return float(v)

    def integer(self, *, min: int | None = None, max: int | None = None) -> int:
        v = self.data
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(f"expected an integer, got {v!r}")
        if (min is not None and v < min) or (max is not None and v > max):
            raise self.fail(f"must be between {min} and {max}, got {v}")
        return v

    def text(self) -> str:
        if not isinstance(self.data, str) or not self.data:
            raise self.fail(f"expected a non-empty string, got {self.data!r}")
        return self.data

    def ident(self) -> str:
        s = self.text()
        if len(s) > MAX_ID_LEN:
            raise self.fail(f"id {s!r} is longer than {MAX_ID_LEN} characters")
        return s

    def vec3(self) -> Vec3:
        v = self.data
        if (
            not isinstance(v, (list, tuple))
            or len(v) != 3
            or any(isinstance(c, bool) or not isinstance(c, (int, float)) or not math.isfinite(c) for c in v)
        ):
            raise self.fail(f"expected [x, y, z] of finite numbers, got {v!r}")
        return (float(v[0]), float(v[1]), float(v[2]))

    def boolean(self) -> bool:
        if not isinstance(self.data, bool):
            raise self.fail(f"expected true or false, got {self.data!r}")
        return self.data


def _load_yaml(path: str | Path) -> Any:
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as e:
        raise ConfigError(p, "", f"cannot read file: {e.strerror or e}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        raise ConfigError(p, "", f"invalid YAML: {where}{getattr(e, 'problem', None) or e}") from None


# --------------------------------------------------------------------------- world


def _named_points(r: _Reader) -> dict[str, Vec3]:
    out: dict[str, Vec3] = {}
    for name in r.mapping():
        out[_Reader(r.file, name, r.sub(str(name))).ident()] = r.child(name).vec3()
    return out


def parse_world(data: Any, source: str | Path = "<memory>") -> World:
    r = _Reader(source, data)
    r.no_extra(["origin", "bounds", "charging_pads", "parking_stations", "tool_stations", "tools", "humans", "towers"])
    o = r.child("origin", required=True)
    o.no_extra(["lat", "lon", "alt"])
    origin = GeoOrigin(
        o.child("lat", required=True).number(min=-90, max=90),
        o.child("lon", required=True).number(min=-180, max=180),
        o.child("alt", 0.0).number(),
    )
    b = r.child("bounds", required=True)
    b.no_extra(["min", "max"])
    bmin, bmax = b.child("min", required=True).vec3(), b.child("max", required=True).vec3()
    if any(lo >= hi for lo, hi in zip(bmin, bmax)):
        raise b.fail("min must be below max on every axis")
    pads = _named_points(r.child("charging_pads", required=True))
    if not pads:
        raise r.fail("at least one charging pad is needed", "charging_pads")
    parking = _named_points(r.child("parking_stations", required=True))
    tool_stations = _named_points(r.child("tool_stations", {}))
    tools: dict[str, Tool] = {}
    tr = r.child("tools", {})
    for name in tr.mapping():
        t = tr.child(name)
        t.no_extra(["mass", "station"])
        station = t.child("station", required=True).text()
        if station not in tool_stations:
            raise t.child("station").fail(f"unknown tool station {station!r}")
        tools[_Reader(source, name, t.key).ident()] = Tool(
            str(name), t.child("mass", required=True).number(min=0), station
        )
    humans = _named_points(r.child("humans", {}))
    towers: dict[str, Tower] = {}
    tw = r.child("towers", {})
    for name in tw.mapping():
        t = tw.child(name)
        t.no_extra(["position", "height"])
        towers[str(name)] = Tower(str(name), t.child("position", required=True).vec3(), t.child("height", 20.0).number(min=0))
    world = World(origin, bmin, bmax, pads, parking, tool_stations, tools, humans, towers, str(source))
    for table, key in ((pads, "charging_pads"), (parking, "parking_stations"), (humans, "humans")):
        for name, p in table.items():
            if not world.in_bounds(p):
                raise ConfigError(source, f"{key}.{name}", f"position {list(p)} is outside the world's bounds")
    return world


def load_world(path: str | Path | None = None) -> World:
    path = Path(path or paths.DEFAULT_WORLD)
    return parse_world(_load_yaml(path), path)


# --------------------------------------------------------------------------- fleet

# PX4 SITL port conventions (docs/design.md §2). Instances 0-9 follow PX4 exactly. PX4 sends every
# instance above 9 to API port 14549; acw gives each of those its own port instead, from
# HIGH_API_PORT_BASE + i, far from the GCS port and from the stub's own bind ranges.
GCS_PORT = 14550
PX4_API_PORT_BASE = 14540
HIGH_API_PORT_BASE = 24540
STUB_GCS_BIND_BASE = 18570
STUB_API_BIND_BASE = 14580


def default_api_port(instance: int) -> int:
    return PX4_API_PORT_BASE + instance if instance < 10 else HIGH_API_PORT_BASE + instance


@dataclass(frozen=True)
class Vehicle:
    """One drone: its ACW type, where it starts, and the ports of its PX4 instance."""

    id: str
    type: AcwType
    instance: int
    start: Vec3
    start_place: str
    api_port: int  # the companion's udpin port (the stub sends offboard/API traffic here)
    port_offset: int = 0  # shifts every port of the run (0 = PX4's ports exactly)

    @property
    def sysid(self) -> int:
        return self.instance + 1

    @property
    def stub_gcs_port(self) -> int:
        return STUB_GCS_BIND_BASE + self.instance + self.port_offset

    @property
    def stub_api_port(self) -> int:
        return STUB_API_BIND_BASE + self.instance + self.port_offset


@dataclass(frozen=True)
class Fleet:
    vehicles: tuple[Vehicle, ...]
    gcs_host: str = "127.0.0.1"
    gcs_port: int = GCS_PORT
    source: str = "<memory>"
    port_offset: int = 0

    def by_id(self, vid: str) -> Vehicle:
        for v in self.vehicles:
            if v.id == vid:
                return v
        raise KeyError(vid)

    def ids(self) -> list[str]:
        return [v.id for v in self.vehicles]


def parse_fleet(data: Any, world: World, source: str | Path = "<memory>") -> Fleet:
    r = _Reader(source, data)
    r.no_extra(["gcs", "vehicles", "port_offset"])
    # port_offset shifts every port of a run, so that several runs (parallel test suites,
    # two campaigns) can share one machine; 0 keeps PX4's ports exactly.
    offset = r.child("port_offset", 0).integer(min=0, max=14000)
    gcs_host, gcs_port = "127.0.0.1", GCS_PORT + offset
    if "gcs" in r.mapping():
        g = r.child("gcs")
        g.no_extra(["host", "port"])
        gcs_host = g.child("host", "127.0.0.1").text()
        gcs_port = g.child("port", GCS_PORT + offset).integer(min=1, max=65535)
    vr = r.child("vehicles", required=True)
    if not isinstance(vr.data, list) or not vr.data:
        raise vr.fail("expected a non-empty list of vehicles")
    vehicles: list[Vehicle] = []
    seen: set[str] = set()
    ports: set[int] = set()
    for i, item in enumerate(vr.data):
        v = _Reader(source, item, f"vehicles[{i}]")
        v.no_extra(["id", "type", "start", "api_port"])
        vid = v.child("id", required=True).ident()
        if vid in seen:
            raise v.child("id").fail(f"duplicate vehicle id {vid!r}")
        seen.add(vid)
        tname = v.child("type", required=True).text()
        try:
            atype = AcwType.parse(tname)
        except ValueError as e:
            raise v.child("type").fail(str(e)) from None
        sr = v.child("start", required=True)
        if isinstance(sr.data, str):
            if sr.data not in world.charging_pads and sr.data not in world.parking_stations:
                raise sr.fail(f"unknown pad or station {sr.data!r}")
            start_place, start = sr.data, world.place(sr.data)
        else:
            start_place, start = "", sr.vec3()
        api_port = v.child("api_port", default_api_port(i) + offset).integer(min=1024, max=65535)
        if api_port == gcs_port or api_port in ports:
            raise v.child("api_port").fail(f"port {api_port} is already used (GCS port or another vehicle)")
        ports.add(api_port)
        vehicles.append(Vehicle(vid, atype, i, start, start_place, api_port, offset))
    return Fleet(tuple(vehicles), gcs_host, gcs_port, str(source), offset)


def load_fleet(path: str | Path | None = None, world: World | None = None) -> Fleet:
    path = Path(path or paths.DEFAULT_FLEET)
    return parse_fleet(_load_yaml(path), world or load_world(), path)


def with_port_offset(fleet: Fleet, offset: int) -> Fleet:
    """The same fleet with every port shifted by `offset` (replacing any earlier offset)."""
    delta = offset - fleet.port_offset
    vehicles = tuple(replace(v, api_port=v.api_port + delta, port_offset=offset) for v in fleet.vehicles)
    return replace(fleet, vehicles=vehicles, gcs_port=fleet.gcs_port + delta, port_offset=offset)


def fleet_to_dict(fleet: Fleet) -> dict[str, Any]:
    """The fleet as fleet.yaml data (for writing a run's files)."""
    return {
        "gcs": {"host": fleet.gcs_host, "port": fleet.gcs_port},
        "port_offset": fleet.port_offset,
        "vehicles": [
            {"id": v.id, "type": v.type.value, "start": v.start_place or list(v.start), "api_port": v.api_port}
            for v in fleet.vehicles
        ],
    }


def synthetic_fleet(world: World, n: int, port_offset: int = 0) -> Fleet:
    """A fleet of n vehicles for stress runs and benchmarks: types cycle, starts on pads."""
    types = [AcwType.PHYSICAL, AcwType.INSPECTION, AcwType.SAFETY, AcwType.SAFETY, AcwType.SAFETY]
    pads = list(world.charging_pads.items())
    vehicles = []
    for i in range(n):
        name, pos = pads[i % len(pads)]
        # Spread vehicles sharing a pad along x so they do not start on top of each other.
        offset = (i // len(pads)) * 1.5
        vehicles.append(
            Vehicle(f"uav_{i + 1}", types[i % len(types)], i, (pos[0] + offset, pos[1], pos[2]),
                    name if offset == 0 else "", default_api_port(i) + port_offset, port_offset)
        )
    return Fleet(tuple(vehicles), gcs_port=GCS_PORT + port_offset, source=f"<synthetic {n}>", port_offset=port_offset)


# --------------------------------------------------------------------------- planner


@dataclass(frozen=True)
class CostWeights:
    """Code 4.7's cost = type × w_type + travel × w_distance + interruption × w_interruption."""

    type: float = 20.0
    distance: float = 1.0
    interruption: float = 3.0


@dataclass(frozen=True)
class Timing:
    """Protocol and controller timings, all in sim seconds (docs/design.md §5, §7)."""

    beacon_period: float = 1.0
    beacon_timeout: float = 5.0
    faked_controller: float = 10.0  # take image, pick tool, deliver tool (thesis §4.4)
    delivery_permission_timeout: float = 60.0
    auto_permit_after: float | None = None  # campaigns grant permission automatically


@dataclass(frozen=True)
class Thresholds:
    """Nearness thresholds of the original code (docs/design.md §5)."""

    near_waypoint: float = 2.0
    near_human_extra: float = 1.0
    near_pad: float = 0.5
    # The pad's charging area (radius, m): a vehicle that touched down within it is on the pad,
    # however far the autopilot drifted while descending (docs/companion.md, "Landing on a pad").
    pad_radius: float = 1.0
    takeoff_altitude: float = 3.0


@dataclass(frozen=True)
class FlightLayers:
    """Altitude-layered transit (docs/companion.md, "Flight scheme"): vehicle instance i
    cruises at `base + (i mod count) × spacing` metres (ENU z), climbing and descending
    vertically at the ends of a leg, so the horizontal legs of two vehicles never share a
    height. Legs shorter than `direct_within` metres horizontally are flown straight.
    `count: 0` turns layering off (straight lines, the thesis's flights).

    Separation (acw.separation, docs/companion.md): before each part of a leg a companion
    waits until no other vehicle's path comes within `clear_horizontal` metres across and
    `clear_vertical` metres up or down of its own — however long that takes: a wait longer
    than `max_hold` sim seconds is reported to the GCS, which resolves it (never given up).
    The GCS sends no drone to an inspection waypoint closer (3-D) than `clear_human` metres
    to a worker (docs/gcs.md, "Blockages")."""

    base: float = 3.5
    spacing: float = 0.75
    count: int = 0
    direct_within: float = 1.0
    clear_horizontal: float = 1.0
    clear_vertical: float = 0.5
    max_hold: float = 30.0
    clear_human: float = 1.0  # the thesis's monitoring distance (1.5 m) minus the arrival tolerance

    @property
    def clearance(self) -> Clearance:
        return Clearance(self.clear_horizontal, self.clear_vertical)

    @property
    def enabled(self) -> bool:
        return self.count > 0

    def altitude(self, instance: int) -> float | None:
        """Transit altitude of vehicle instance i (None: layering off)."""
        if not self.enabled:
            return None
        return self.base + (instance % self.count) * self.spacing

    @property
    def low(self) -> float:
        return self.base

    @property
    def high(self) -> float:
        return self.base + max(0, self.count - 1) * self.spacing


# Metres beyond a pad's charging area and the horizontal clearance at which a vehicle waits.
PAD_WAIT_MARGIN = 0.5


@dataclass(frozen=True)
class PlannerConfig:
    policy: str = "default"
    energy: EnergyModel = field(default_factory=EnergyModel)
    weights: CostWeights = field(default_factory=CostWeights)
    timing: Timing = field(default_factory=Timing)
    thresholds: Thresholds = field(default_factory=Thresholds)
    max_monitor_number: int = 8
    max_inspectors: int = 8
    # A Recharge charges to `recharge_target` ("full") or, with `recharge_mode` "needed", to
    # what the rest of that agent's queue needs plus the reserve and `recharge_margin`, when
    # that is less (docs/planner.md, "Recharges").
    recharge_target: float = 0.95
    recharge_mode: str = "needed"
    recharge_margin: float = 0.05
    # Cut an inspection route around recharges (docs/planner.md, "Fragmentation").
    fragment: bool = True
    # Pads shared in time between vehicles (docs/planner.md, "Pads"): off, each vehicle
    # recharges only on a pad of its own, as a companion that does not yet check a pad is
    # free before it lands needs.
    shared_pads: bool = False
    source: str = "<memory>"
    flight: FlightLayers = field(default_factory=FlightLayers)

    @property
    def pad_wait_distance(self) -> float:
        """How far beside a pad (m) a vehicle waits for it, in the air or landed: beyond the
        clearance of every vehicle in the pad's charging area, so the one standing there can
        always climb out (the companion flies it, the planner's replay counts the hop from it)."""
        return self.thresholds.pad_radius + self.flight.clear_horizontal + PAD_WAIT_MARGIN

    def __post_init__(self) -> None:
        # The one place flight layers reach the energy model, so planner, companion and the
        # GCS's drain learning budget the same (longer) layered legs.
        f, e = self.flight, self.energy
        layers = (f.low, f.high, f.direct_within) if f.enabled else (None, None, e.transit_direct_within)
        if (e.transit_low, e.transit_high, e.transit_direct_within) != layers:
            object.__setattr__(self, "energy", replace(e, transit_low=layers[0], transit_high=layers[1],
                                                       transit_direct_within=layers[2]))


POLICIES = ("thesis", "default")


def _dataclass_from(r: _Reader, cls: type[DataclassInstance], optional: frozenset[str] = frozenset()) -> Any:
    """Build a flat dataclass of numbers from a mapping, keeping defaults for absent keys."""
    defaults = cls()
    names = [f for f in cls.__dataclass_fields__]
    r.no_extra(names)
    kwargs = {}
    for name in names:
        if name in r.mapping():
            c = r.child(name)
            kwargs[name] = None if (c.data is None and name in optional) else c.number(min=0)
        else:
            kwargs[name] = getattr(defaults, name)
    return cls(**kwargs)


def parse_planner(data: Any, source: str | Path = "<memory>") -> PlannerConfig:
    r = _Reader(source, data if data is not None else {})
    r.no_extra(["policy", "energy", "weights", "timing", "thresholds", "max_monitor_number", "max_inspectors",
                "recharge", "fragment", "shared_pads", "flight"], hint={"recharge_target": "moved to recharge: {level: ...}"})
    policy = r.child("policy", "default").text()
    if policy not in POLICIES:
        raise r.child("policy").fail(f"unknown policy {policy!r} (choose from {', '.join(POLICIES)})")
    er = r.child("energy", {})
    layer_keys = [k for k in ("transit_low", "transit_high", "transit_direct_within") if k in er.mapping()]
    if layer_keys:
        raise er.child(layer_keys[0]).fail("set by the flight: section, not under energy:")
    energy = _dataclass_from(er, EnergyModel)
    try:
        energy.check()
    except ValueError as e:
        raise r.fail(str(e), "energy") from None
    timing = _dataclass_from(r.child("timing", {}), Timing, frozenset({"auto_permit_after"}))
    if timing.beacon_period <= 0 or timing.beacon_timeout <= timing.beacon_period:
        raise r.fail("beacon_timeout must be longer than beacon_period > 0", "timing")
    return PlannerConfig(
        policy=policy,
        energy=energy,
        weights=_dataclass_from(r.child("weights", {}), CostWeights),
        timing=timing,
        thresholds=_dataclass_from(r.child("thresholds", {}), Thresholds),
        max_monitor_number=r.child("max_monitor_number", 8).integer(min=1, max=64),
        max_inspectors=r.child("max_inspectors", 8).integer(min=1, max=16),
        **_recharge(r.child("recharge", {}), energy),
        fragment=r.child("fragment", True).boolean(),
        shared_pads=r.child("shared_pads", False).boolean(),
        source=str(source),
        flight=_flight_layers(r.child("flight", {})),
    )


RECHARGE_MODES = ("needed", "full")


def _recharge(r: _Reader, energy: EnergyModel) -> dict[str, Any]:
    """The `recharge:` section: how far a planned Recharge charges."""
    r.no_extra(["target", "level", "margin"])
    mode = r.child("target", "needed").text()
    if mode not in RECHARGE_MODES:
        raise r.child("target").fail(f"unknown recharge target {mode!r} (choose from {', '.join(RECHARGE_MODES)})")
    level = r.child("level", 0.95).number(min=0.1, max=1.0)
    if level <= energy.reserve:
        raise r.child("level").fail(f"the full level ({level:g}) must be above the energy reserve ({energy.reserve:g})")
    margin = r.child("margin", 0.05).number(min=0.0, max=0.5)
    return {"recharge_target": level, "recharge_mode": mode, "recharge_margin": margin}


def _flight_layers(r: _Reader) -> FlightLayers:
    r.no_extra(["base", "spacing", "count", "direct_within", "clear_horizontal", "clear_vertical", "max_hold", "clear_human"])
    d = FlightLayers()
    count = r.child("count", d.count).integer(min=0, max=64)
    spacing = r.child("spacing", d.spacing).number(min=0)
    if count > 1 and spacing < 0.5:
        raise r.fail("spacing must be at least 0.5 m (the separation kept between layers)", "spacing")
    vertical = r.child("clear_vertical", d.clear_vertical).number(min=0)
    if count > 1 and vertical > spacing:
        raise r.fail(f"clear_vertical ({vertical:g} m) must not exceed the layer spacing ({spacing:g} m), "
                     "or cruising vehicles on neighbouring layers would block each other", "clear_vertical")
    return FlightLayers(base=r.child("base", d.base).number(min=0), spacing=spacing, count=count,
                        direct_within=r.child("direct_within", d.direct_within).number(min=0),
                        clear_horizontal=r.child("clear_horizontal", d.clear_horizontal).number(min=0),
                        clear_vertical=vertical, max_hold=r.child("max_hold", d.max_hold).number(min=0, strict_min=True),
                        clear_human=r.child("clear_human", d.clear_human).number(min=0))


def load_planner(path: str | Path | None = None) -> PlannerConfig:
    path = Path(path or paths.DEFAULT_PLANNER)
    return parse_planner(_load_yaml(path), path)
