"""The stub process: N PX4-style vehicles in one asyncio loop (docs/design.md §1, §2, §7).

A fixed-step loop advances every vehicle by DT sim seconds and sends the streams that
are due, keeping sim time at K × wall time (`--speedup K`, acw.simclock). When the CPU
cannot keep up, the loop does a bounded number of catch-up steps per wake-up and the
lag shows (status line, `Stub.lag`) instead of the loop spiralling.

From Python (tests, campaigns)::

    async with Stub(StubConfig(world, fleet, key=key, speedup=20)) as stub:
        ...  # stub.vehicle("uav_1"), await stub.wait_until(lambda: ...)
"""

from __future__ import annotations

import asyncio
import logging
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

from acw.config import Fleet, Vehicle, synthetic_fleet
from acw.energy import EnergyModel
from acw.simclock import SimClock
from acw.world import World
from sitl_stub.autopilot import Autopilot
from sitl_stub.console import table
from sitl_stub.journal import Journal
from sitl_stub.link import Addr, Link
from sitl_stub.profile import profile
from sitl_stub.streams import default_intervals
from sitl_stub.telemetry import prefill_geodetic
from sitl_stub.vehicle import SimVehicle

log = logging.getLogger("acw.sitl")

DT = 0.02  # sim seconds per physics step (50 Hz)
MAX_CATCHUP = 50  # steps per wake-up before yielding to I/O
MIN_SLEEP = 0.002  # wall seconds: do several steps per wake-up at high speedups
IDLE_EVERY = 10  # idle vehicles are stepped every 10th step (5 Hz of sim time)
BOOT_UNINIT = 3.0  # sim s: PX4 SITL's HEARTBEAT says UNINIT this long after boot
BOOT_READY = 10.0  # sim s: PX4 SITL refuses arming ("Resolve system health failures first") this long
OFFBOARD_WALL_ALLOWANCE = 0.5  # wall seconds of setpoint silence always tolerated (see SimVehicle)


@dataclass
class StubConfig:
    world: World
    fleet: Fleet
    energy: EnergyModel = field(default_factory=EnergyModel)
    speedup: float = 1.0
    key: bytes | None = None  # MAVLink 2 signing key of the GCS link; None = --insecure
    vehicles: int | None = None  # extend (or cut) the fleet to this many vehicles
    outs: list[Addr] = field(default_factory=list)  # extra GCS-link outputs (--out)
    journal: Path | None = None
    status_every: float = 0.0  # wall seconds between state tables (0 = never)
    bind_host: str = "0.0.0.0"
    api_host: str = "127.0.0.1"  # where the companions listen (udpin)
    dt: float = DT
    px4_profile: str = "current"  # which PX4's answers (sitl_stub.profile: current, v1.15)
    rates: str = "light"  # stream rate set (sitl_stub.streams: light, px4)
    boot_uninit: float = BOOT_UNINIT  # sim s of HEARTBEAT UNINIT after start, as PX4
    boot_ready: float = BOOT_READY  # sim s before arming is allowed (PX4's health checks)


# MAVLink system ids are one byte; acw's tools use 250 and the GCS 255 (acw.link.endpoint).
MAX_VEHICLES = 249


def fleet_vehicles(world: World, fleet: Fleet, n: int | None) -> list[Vehicle]:
    """The fleet's vehicles, extended with synthetic ones (acw.config.synthetic_fleet) or cut to n."""
    if max(n or 0, len(fleet.vehicles)) > MAX_VEHICLES:
        raise ValueError(f"at most {MAX_VEHICLES} vehicles: MAVLink system ids are 1..255 and acw uses 250..255")
    vs = list(fleet.vehicles)
    if n is None or n == len(vs):
        return vs
    if n < len(vs):
        return vs[:n]
    ids = {v.id for v in vs}
    ports = {v.api_port for v in vs} | {fleet.gcs_port}
    for extra in synthetic_fleet(world, n, fleet.port_offset).vehicles[len(vs):]:
        vid = extra.id if extra.id not in ids else f"sim_{extra.instance + 1}"
        if extra.api_port in ports:
            raise ValueError(f"synthetic vehicle {vid}: API port {extra.api_port} is taken")
        ids.add(vid)
        ports.add(extra.api_port)
        vs.append(replace(extra, id=vid))
    return vs


class Stub:
    def __init__(self, cfg: StubConfig) -> None:
        self.cfg = cfg
        self.clock = SimClock(cfg.speedup)
        self.sim_time = 0.0
        self.journal = Journal(cfg.journal)
        self.specs = fleet_vehicles(cfg.world, cfg.fleet, cfg.vehicles)
        self.profile = profile(cfg.px4_profile)
        default_intervals(cfg.rates)  # ValueError now for an unknown rate set
        if not (0 <= cfg.boot_uninit <= 3600 and 0 <= cfg.boot_ready <= 3600):
            raise ValueError("boot delays must be between 0 and 3600 sim seconds")
        self.autopilots: list[Autopilot] = []
        self._by_id: dict[str, Autopilot] = {}
        self._task: asyncio.Task | None = None
        self._tick_event = asyncio.Event()
        self.steps = 0
        self.errors = 0  # exceptions caught in the loop (should stay 0)
        self._step_index = 0
        self.lag = 0.0
        self.started_wall = 0.0

    # ------------------------------------------------------------------ lifecycle

    async def start(self) -> Stub:
        cfg = self.cfg
        gcs = (cfg.fleet.gcs_host, cfg.fleet.gcs_port)
        try:
            for spec in self.specs:
                v = SimVehicle(spec.id, spec.sysid, spec.start, cfg.world, cfg.energy, self.profile,
                               uninit_until=cfg.boot_uninit, ready_at=cfg.boot_ready)
                v.min_loss_time = OFFBOARD_WALL_ALLOWANCE * cfg.speedup
                ap = Autopilot(v, cfg.world, self.now, spec.instance, cfg.speedup, cfg.rates)
                ap.on_event = self._on_event
                for name, port, dest, key, outs in (
                    ("gcs", spec.stub_gcs_port, gcs, cfg.key, list(cfg.outs)),
                    ("api", spec.stub_api_port, (cfg.api_host, spec.api_port), None, []),
                ):
                    link = Link(name, spec.id, spec.sysid, (cfg.bind_host, port), dest, ap.handle, key=key,
                                outs=outs, link_id=spec.instance & 0xFF)
                    link.on_lock = lambda lk, addr, vid=spec.id: self._on_event(
                        {"event": "partner", "vehicle": vid, "link": lk.name, "peer": f"{addr[0]}:{addr[1]}"})
                    await link.open()
                    ap.add_link(link)
                self.autopilots.append(ap)
                self._by_id[spec.id] = ap
        except BaseException:
            self._close_links()
            raise
        self.clock = SimClock(cfg.speedup)
        self.started_wall = time.monotonic()
        self.journal.write(0.0, {"event": "start", "vehicles": len(self.specs), "speedup": cfg.speedup,
                                 "signing": cfg.key is not None})
        self._task = asyncio.create_task(self._run(), name="sitl-stub")
        return self

    async def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()
            try:
                await self._task
            except asyncio.CancelledError:
                pass
            self._task = None
        self._close_links()
        self.journal.write(self.sim_time, {"event": "stop"})
        self.journal.close()

    def _close_links(self) -> None:
        for ap in self.autopilots:
            for link in ap.links.values():
                link.close()

    async def __aenter__(self) -> Stub:
        return await self.start()

    async def __aexit__(self, *exc) -> None:
        await self.stop()

    async def serve_forever(self) -> None:
        assert self._task is not None
        await self._task

    # ------------------------------------------------------------------ queries

    def now(self) -> float:
        return self.sim_time

    def autopilot(self, vid: str) -> Autopilot:
        return self._by_id[vid]

    def vehicle(self, vid: str) -> SimVehicle:
        return self._by_id[vid].vehicle

    def link(self, vid: str, name: str) -> Link:
        return self._by_id[vid].links[name]

    @property
    def vehicles(self) -> list[SimVehicle]:
        return [ap.vehicle for ap in self.autopilots]

    def pads(self) -> dict[str, list[SimVehicle]]:
        """Every charging pad of the world → the vehicles standing on it now (landed within
        SIM_BAT_PAD_R), in fleet order; [] for a free pad. More than one is a shared pad —
        journaled as `pad_shared`, which a run with enough pad slots must never see."""
        out: dict[str, list[SimVehicle]] = {name: [] for name in self.cfg.world.charging_pads}
        for v in self.vehicles:
            if v.standing_pad is not None:
                out.setdefault(v.standing_pad, []).append(v)
        return out

    async def wait_until(self, predicate: Callable[[], bool], timeout: float | None = 30.0) -> None:
        """Wait (wall seconds; None: forever) until predicate() holds after the sim steps of a
        loop turn; TimeoutError otherwise."""
        async def waiter() -> None:
            while not predicate():
                self._tick_event.clear()
                await self._tick_event.wait()
        await asyncio.wait_for(waiter(), timeout)

    async def run_for(self, sim_seconds: float, timeout: float | None = None) -> None:
        """Wait until sim_seconds of sim time have passed."""
        end = self.sim_time + sim_seconds
        await self.wait_until(lambda: self.sim_time >= end, timeout or 10 + 2 * sim_seconds / self.cfg.speedup)

    # ------------------------------------------------------------------ the loop

    def _on_event(self, e: dict) -> None:
        kind = e.get("event")
        if kind in ("pad_arrived", "pad_left"):
            # Who stands on the pad after this change: the vehicles' state after the whole
            # step (events are drained after every vehicle stepped), not a running count.
            on_it = self.pads().get(e["pad"], [])
            e = {**e, "occupants": [v.id for v in on_it]}
            self.journal.write(self.sim_time, e)
            if kind == "pad_arrived" and len(on_it) > 1:
                self.journal.write(self.sim_time, {"event": "pad_shared", "pad": e["pad"],
                                                   "occupants": [v.id for v in on_it],
                                                   "sysids": [v.sysid for v in on_it]})
            return
        self.journal.write(self.sim_time, e)

    def _error(self, vid: str, where: str) -> None:
        self.errors += 1
        if self.errors <= 20:  # log the first ones in full, then only count
            log.exception("%s: error in %s", vid, where)

    async def _run(self) -> None:
        dt = self.cfg.dt
        next_status = time.monotonic() + self.cfg.status_every if self.cfg.status_every > 0 else None
        aps = self.autopilots
        while True:
            target = self.clock.now()
            n = 0
            while self.sim_time + dt <= target and n < MAX_CATCHUP:
                t = self.sim_time + dt
                self._step_index += 1
                slot = self._step_index % IDLE_EVERY
                for i, ap in enumerate(aps):
                    v = ap.vehicle
                    # Vehicles sitting disarmed on the ground only need their battery advanced:
                    # step them at 1/IDLE_EVERY of the rate (staggered), with the elapsed dt.
                    if v.armed or v.in_air or i % IDLE_EVERY == slot:
                        try:
                            v.step(t - v.stepped_at, t)
                        except Exception:  # a bug in one vehicle must not stop the others
                            self._error(v.id, "step")
                        v.stepped_at = t
                self.sim_time = t
                moving = [ap.vehicle for ap in aps if ap.vehicle.in_air and ap.position_due(t)]
                if moving:
                    prefill_geodetic(moving, self.cfg.world.origin)
                for ap in aps:
                    try:
                        ap.tick(t)
                    except Exception:
                        self._error(ap.vehicle.id, "tick")
                n += 1
            self.steps += n
            self.lag = max(0.0, self.clock.now() - self.sim_time)
            if n:
                self._tick_event.set()
            wall = time.monotonic()
            if next_status is not None and wall >= next_status:
                next_status = wall + self.cfg.status_every
                self.print_status()
            if n >= MAX_CATCHUP:
                await asyncio.sleep(0)  # behind: let I/O in, then keep catching up
            else:
                wait = (self.sim_time + dt - self.clock.now()) / self.cfg.speedup
                await asyncio.sleep(max(MIN_SLEEP, wait))

    # ------------------------------------------------------------------ status

    def link_summary(self, ap: Autopilot) -> str:
        parts = []
        for name, link in ap.links.items():
            state = "CUT" if link.fault.cut else ("ok" if link.partner else "waiting")
            if link.fault.loss:
                state += f" {link.fault.loss * 100:.0f}%loss"
            if link.fault.delay:
                state += f" +{link.fault.delay * 1000 * self.cfg.speedup:.0f}ms"
            parts.append(f"{name}:{state}")
        return " ".join(parts)

    def print_status(self, out=None) -> None:
        out = out or sys.stdout
        links = {ap.vehicle.id: self.link_summary(ap) for ap in self.autopilots}
        print(table(self.sim_time, self.vehicles, links, self.lag, self.pads()), file=out, flush=True)
