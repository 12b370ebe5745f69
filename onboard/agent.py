"""The Agent Behaviour Manager process (thesis §4.3, Code 4.8).

1-3. read the agent's id, type and the configuration files;   (AgentOptions)
4.   configure communications: MAVSDK to the autopilot, the acw link to the GCS;
5-8. load the behaviour tree (XML), bind its nodes, start the BT loggers;
9.   wait until the vehicle is ready;
10.  loop while the tree runs: planner-beacon time-out and battery checks (emergency
     protocol), one tick, BT status on change; beacons go out at 1 Hz meanwhile.
Mission over: the tree flies to the parking station and lands; the root succeeds, the tree
is stopped, the process exits 0.
"""

from __future__ import annotations

import asyncio
import signal
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from py_trees.common import Status

from acw.config import Fleet, PlannerConfig, Vehicle
from acw.energy import nearest_pad
from acw.simclock import SimClock
from acw.tasks import AcwType
from acw.world import World
from onboard.autopilot import MavsdkAutopilot
from onboard.bt.loader import default_tree_path, load_tree
from onboard.bt.nodes import registry
from onboard.bt.status import StatusTracker
from onboard.context import AgentContext
from onboard.emergency import check_battery, check_failsafe, check_planner_beacon
from onboard.flight import land_here
from onboard.gcs_link import GcsLink
from onboard.log import AgentLog, TransitionLog
from onboard.pads import claim_pad
from onboard.ports import AutopilotPort, FlightError

# However high the speedup, the tree is not ticked faster than this (wall seconds).
MIN_TICK_WALL = 0.02
# BT status goes out on change, at most this often (wall seconds), and at least every second (sim).
BT_STATUS_MIN_WALL = 0.1
# Unchanged status is repeated every sim second, but not more often than this (wall seconds).
BT_STATUS_REPEAT_WALL = 0.5
# Mission over: a vehicle not parked within this many sim seconds more than the flight to its
# station takes (BackToStation failing again and again, a failsafe that keeps it in the air)
# is landed where it is, so the process ends. The flight counts: pads are shared, and the one
# a vehicle charged on may be far from its station (a long line, docs/scenarios.md).
MISSION_OVER_LIMIT = 90.0
# Sim seconds a companion started in the air waits for the GCS's traffic picture before it
# takes the vehicle home on the layers alone.
RECOVER_GCS_WAIT = 10.0
# Exit status when even that landing fails: the vehicle is left in the air, the reason logged.
EXIT_CANNOT_LAND = 3
# Sim seconds the land-in-place may take in all (descent, touch-down, disarm), whoever lands.
LAND_IN_PLACE_LIMIT = 150.0
# Wall seconds the shutdown gives the vehicle's hold command (SIGTERM/SIGINT while airborne).
HOLD_ON_EXIT_TIMEOUT = 3.0
# Adapter events that are also console lines: (level, text made from the event's fields).
CONSOLE_EVENTS: dict[str, tuple[str, Callable[[dict[str, Any]], str]]] = {
    "autopilot_link_failed": ("warn", lambda f: f"Autopilot link failed: {f.get('reason')}; no more commands"),
    "autopilot_link_recovered": ("info", lambda f: f"Autopilot link usable again (was: {f.get('was')})"),
    "param_unavailable": ("warn", lambda f: f"Parameter {f.get('name')} unavailable ({f.get('error')}): "
                                            f"{f.get('consequence', 'ignored')}"),
}


@dataclass
class AgentOptions:
    agent_id: str
    world: World
    fleet: Fleet
    planner: PlannerConfig
    acw_type: AcwType | None = None  # default: the fleet file's
    autopilot_url: str | None = None  # default: udpin://0.0.0.0:<api_port>
    gcs: tuple[str, int] | None = None  # default: the fleet file's GCS address
    speedup: float = 1.0
    key: bytes | None = None  # None: unsigned (--insecure)
    journal: Path | None = None
    bt_log: Path | None = None
    tlog: Path | None = None
    tree: Path | None = None
    tick_rate: float = 10.0  # Hz of sim time
    connect_timeout: float | None = None  # wall seconds to wait for the autopilot (None: forever)
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def vehicle(self) -> Vehicle:
        return self.fleet.by_id(self.agent_id)

    def autopilot_address(self) -> str:
        return self.autopilot_url or f"udpin://0.0.0.0:{self.vehicle.api_port}"

    def gcs_address(self) -> tuple[str, int]:
        return self.gcs or (self.fleet.gcs_host, self.fleet.gcs_port)


def home_pad(world: World, vehicle: Vehicle) -> str:
    """The agent's own pad: where it starts if that is a pad, else the nearest one."""
    if vehicle.start_place in world.charging_pads:
        return vehicle.start_place
    found = nearest_pad(world, vehicle.start)
    return found[0] if found else next(iter(world.charging_pads))


def parking_station(world: World, vehicle: Vehicle) -> str:
    """Instance i parks at the i-th parking station of the world file (wrapping around)."""
    names = list(world.parking_stations)
    return names[vehicle.instance % len(names)]


class Agent:
    def __init__(self, opts: AgentOptions, *, autopilot: AutopilotPort | None = None) -> None:
        self.opts = opts
        vehicle = opts.vehicle
        self.clock = SimClock(opts.speedup)
        self.log = AgentLog(opts.agent_id, self.clock.now, journal=opts.journal)
        self.autopilot = autopilot or MavsdkAutopilot(opts.autopilot_address(), opts.world.origin,
                                                      on_event=self._autopilot_event)
        self.ctx = AgentContext(
            agent_id=opts.agent_id, acw_type=opts.acw_type or vehicle.type, world=opts.world, planner=opts.planner,
            clock=self.clock, autopilot=self.autopilot, log=self.log, sysid=vehicle.sysid,
            home_pad=home_pad(opts.world, vehicle), parking=parking_station(opts.world, vehicle),
            transit_altitude=opts.planner.flight.altitude(vehicle.instance),
        )
        # Load before connecting anything: a bad tree file fails at once, with file and line.
        self.tree = load_tree(opts.tree or default_tree_path(), registry(self.ctx))
        self.link: GcsLink | None = None
        self._stop = asyncio.Event()
        self.exit_code = 0

    def _autopilot_event(self, name: str, fields: dict[str, Any]) -> None:
        """The adapter's events: journaled; link failures and missing parameters also on the console."""
        self.log.event(name, **fields)
        shown = CONSOLE_EVENTS.get(name)
        if shown is not None:
            level, text = shown
            (self.log.warn if level == "warn" else self.log.info)("Autopilot", text(fields))

    def request_stop(self, code: int = 143) -> None:
        self.exit_code = code
        self._stop.set()

    async def run(self) -> int:
        opts, ctx, log = self.opts, self.ctx, self.log
        log.event("start", vehicle=opts.agent_id, type=ctx.acw_type.value, autopilot=opts.autopilot_address(),
                  gcs=list(opts.gcs_address()), speedup=opts.speedup, tree=self.tree.source,
                  home_pad=ctx.home_pad, parking=ctx.parking, signing=opts.key is not None)
        transitions = TransitionLog(opts.bt_log)
        tracker = StatusTracker(self.tree, transitions, self.clock.now)
        try:
            if not await self._connect():
                return self.exit_code or 1
            log.info("AgentNode", f"{opts.agent_id} initialized. State: 0")
            log.event("ready", position=list(ctx.position or ()), battery=ctx.battery)
            if not await self._until_stopped(self._recover_in_air()):
                return self.exit_code
            await self._loop(tracker)
        finally:
            await self._shutdown(tracker, transitions)
        return self.exit_code

    async def _connect(self) -> bool:
        opts, log = self.opts, self.log
        ap = self.autopilot
        if isinstance(ap, MavsdkAutopilot):
            log.info("AgentNode", f"Connecting to the autopilot on {opts.autopilot_address()}")
            connect = asyncio.ensure_future(self._connect_autopilot(ap))
            stop = asyncio.ensure_future(self._stop.wait())
            done, _ = await asyncio.wait({connect, stop}, return_when=asyncio.FIRST_COMPLETED)
            if connect not in done:
                connect.cancel()
                return False
            stop.cancel()
            try:
                connect.result()
            except FlightError as e:
                log.error("AgentNode", str(e))
                log.event("autopilot_error", error=str(e))
                self.exit_code = 1
                return False
        self.link = GcsLink(self.ctx, opts.gcs_address(), opts.vehicle.sysid, opts.key, self.clock,
                            tlog=str(opts.tlog) if opts.tlog else None)
        await self.link.start()
        self.ctx.uplink = self.link
        return True

    async def _until_stopped(self, work: Any) -> bool:
        """Run `work` unless SIGTERM/SIGINT comes first (then cancel it); True if it ran."""
        job = asyncio.ensure_future(work)
        stop = asyncio.ensure_future(self._stop.wait())
        done, _ = await asyncio.wait({job, stop}, return_when=asyncio.FIRST_COMPLETED)
        stop.cancel()
        if job not in done:
            job.cancel()
            return False
        job.result()
        return True

    async def _recover_in_air(self) -> None:
        """A companion (re)started while its vehicle flies — after a crash of the previous
        one, PX4 hovering it where it was left — first takes it somewhere safe: up to its own
        layer, across, down onto its pad (each part negotiated like any other, so it crosses
        nobody's path; the pad only once it is free, else its parking station), and lands.
        Only then does the tree take tasks."""
        ctx, log, ap = self.ctx, self.log, self.ctx.autopilot
        if not ap.in_air or ctx.vehicle_failsafe():
            return
        log.warn("AgentNode", "The vehicle is already in the air: taking it to its layer and its pad first")
        log.event("recover_in_air", position=list(ap.position or ()), pad=ctx.home_pad)
        # The traffic picture first (the GCS relays it within a beacon period): bounded —
        # without a GCS the layers alone keep it apart, as for any flight home.
        deadline = self.clock.now() + RECOVER_GCS_WAIT
        while not (ctx.gcs_connected and ctx.picture.rounds > 0) and self.clock.now() < deadline:
            await asyncio.sleep(self.clock.wall(0.2))
        try:
            # Its pad only once it is free (onboard.pads); taken, its parking station instead.
            got = await claim_pad(ctx, "recover")
            if got is not None:
                await land_here(ctx, "recover")
        except FlightError as e:
            log.error("AgentNode", f"Could not take the vehicle to its pad: {e}")
            log.event("recover_failed", error=str(e))
            return
        log.event("recovered", pad=got[0] if got else "", station="" if got else ctx.parking,
                  position=list(ap.position or ()))

    async def _connect_autopilot(self, ap: MavsdkAutopilot) -> None:
        log = self.log
        await ap.connect(self.opts.connect_timeout, log=lambda s: log.info("AgentNode", s))
        await ap.wait_ready()

    async def _loop(self, tracker: StatusTracker) -> None:
        ctx, root = self.ctx, self.tree.root
        period = max(1.0 / (self.opts.tick_rate * self.opts.speedup), MIN_TICK_WALL)
        last_sent_wall, last_sent_sim = 0.0, -1e9
        over_since: float | None = None
        over_limit = MISSION_OVER_LIMIT
        while not self._stop.is_set():
            if ctx.mission_over:
                if over_since is None:
                    over_since, over_limit = self.clock.now(), self._mission_over_limit()
                if self.clock.now() - over_since > over_limit:
                    await self._land_where_it_is(over_limit)
                    return
            grounded = check_failsafe(ctx)
            if grounded:
                if ctx.mission_over and not ctx.autopilot.in_air:
                    self.log.warn("AgentNode", "Mission over while the vehicle's failsafe rules: stopping here")
                    self.log.event("mission_over_done", reached_station=False, reason=ctx.failsafe_reported)
                    return
            else:
                was_connected = ctx.gcs_connected
                check_planner_beacon(ctx)
                if was_connected and not ctx.gcs_connected and self.link and self.link.ep:
                    self.log.event("link_stats", **self.link.ep.stats.as_dict())
                    self.link.forget_queue_version()
                check_battery(ctx)
                root.tick_once()
            tracker.update()
            wall, sim = time.monotonic(), self.clock.now()
            if self.link and ((tracker.changed and wall - last_sent_wall >= BT_STATUS_MIN_WALL)
                              or (sim - last_sent_sim >= 1.0 and wall - last_sent_wall >= BT_STATUS_REPEAT_WALL)):
                self.link.send_bt_status(tracker.states, tracker.hash)
                tracker.changed = False
                last_sent_wall, last_sent_sim = wall, sim
            if root.status == Status.SUCCESS:
                self.log.event("mission_over_done", reached_station=True, position=list(ctx.position or ()))
                return
            try:
                await asyncio.wait_for(self._stop.wait(), period)
            except TimeoutError:
                pass

    def _mission_over_limit(self) -> float:
        """Sim seconds mission over may take: MISSION_OVER_LIMIT plus the flight from here to
        the parking station (acw.energy's flight time)."""
        ctx = self.ctx
        pos = ctx.position
        station = ctx.parking_station()[1]
        return MISSION_OVER_LIMIT + (ctx.planner.energy.flight_time(pos, station) if pos is not None else 0.0)

    async def _land_where_it_is(self, limit: float = MISSION_OVER_LIMIT) -> None:
        """Mission over took too long: stop the tree and land here; exit 3 if that fails too.
        Bounded (LAND_IN_PLACE_LIMIT sim s) and ended at once by SIGTERM/SIGINT."""
        ctx, log = self.ctx, self.log
        self.tree.root.stop(Status.INVALID)
        ap = ctx.autopilot
        log.warn("AgentNode", f"Mission over: not parked after {limit:.0f} s, landing where the vehicle is")
        if ap.in_air and ctx.vehicle_failsafe():
            # The vehicle's own failsafe (or a lost autopilot) owns it: wait, never fight it.
            landing = wait_until_landed(ctx, LAND_IN_PLACE_LIMIT)
        else:
            landing = land_here(ctx, "AgentNode")
        work = asyncio.ensure_future(asyncio.wait_for(landing, self.clock.wall(LAND_IN_PLACE_LIMIT)))
        stop = asyncio.ensure_future(self._stop.wait())
        try:
            await asyncio.wait({work, stop}, return_when=asyncio.FIRST_COMPLETED)
        finally:
            stop.cancel()
        if not work.done():
            work.cancel()
            log.warn("AgentNode", "Mission over: stopped while landing where the vehicle is")
            log.event("mission_over_done", reached_station=False, reason="stopped while landing",
                      position=list(ctx.position or ()))
            return
        error = work.exception()
        if isinstance(error, TimeoutError):
            error = FlightError(f"landing not done within {LAND_IN_PLACE_LIMIT:.0f} s")
        if error is not None:
            reason = str(error) if isinstance(error, FlightError) else f"{type(error).__name__}: {error}"
            log.error("AgentNode", f"Mission over: cannot land ({reason}); leaving the vehicle as it is")
            log.event("mission_over_done", reached_station=False, reason=f"cannot land: {reason}",
                      position=list(ctx.position or ()))
            self.exit_code = EXIT_CANNOT_LAND
            return
        log.event("mission_over_done", reached_station=False, reason="landed where it was",
                  position=list(ctx.position or ()))

    async def _hold_on_exit(self) -> None:
        """Stopped by a signal while airborne: ask the vehicle to hold where it is (bounded; not
        during its own failsafe, a landing or with a failed link — nothing waits on a stuck call)."""
        ap = self.autopilot
        if not isinstance(ap, MavsdkAutopilot) or not ap.in_air or not ap.connected or ap.failsafe:
            return
        if ap.flight_mode == "LAND":
            return  # landing: let it land
        try:
            await asyncio.wait_for(ap.hold(timeout=HOLD_ON_EXIT_TIMEOUT), HOLD_ON_EXIT_TIMEOUT + 0.5)
            self.log.info("AgentNode", "Stopping: the vehicle holds where it is")
            self.log.event("hold_on_exit", ok=True)
        except (FlightError, TimeoutError) as e:
            self.log.warn("AgentNode", f"Stopping: the vehicle did not take the hold ({e or 'timed out'})")
            self.log.event("hold_on_exit", ok=False, error=str(e) or "timed out")

    async def _shutdown(self, tracker: StatusTracker, transitions: TransitionLog) -> None:
        root = self.tree.root
        root.stop(Status.INVALID)  # halts whatever still runs (Code 5.9's halt lines)
        tracker.update()
        if self._stop.is_set():
            await self._hold_on_exit()
        if self.link is not None:
            try:
                self.link.send_bt_status(tracker.states, tracker.hash)
                self.link.send_beacon()
            except Exception:  # noqa: BLE001 - closing anyway
                pass
            await self.link.close()
        if isinstance(self.autopilot, MavsdkAutopilot):
            self.autopilot.close()
        self.log.info("AgentNode", "BT stopped, ending")
        self.log.event("stop", exit_code=self.exit_code, images=len(self.ctx.images))
        transitions.close()
        self.log.close()


async def wait_until_landed(ctx: AgentContext, timeout: float) -> None:
    """Wait (sim s) for the vehicle to be on the ground, whoever lands it; FlightError on time-out."""
    deadline = ctx.clock.now() + timeout
    while ctx.autopilot.in_air:
        if ctx.clock.now() > deadline or not ctx.autopilot.connected:
            raise FlightError("still in the air" if ctx.autopilot.connected else "autopilot lost")
        await asyncio.sleep(max(0.01, ctx.clock.wall(0.5)))


class UnjoinedExecutor(ThreadPoolExecutor):
    """A thread pool whose shutdown never waits for its threads (onboard.cli's exit watchdog
    bounds the interpreter's own join at exit)."""

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        super().shutdown(wait=False, cancel_futures=True)


def agent_command(agent_id: str, *, python: str | None = None, **options: Any) -> list[str]:
    """argv to start a companion as its own process (campaign runner), e.g.
    ``agent_command("uav_1", speedup=20, key="k.key", journal="runs/uav_1.jsonl", port_offset=100)``.
    Option names are `acw agent`'s long options with underscores; True adds a flag
    (``insecure=True``), None or False leaves the option out."""
    import sys

    argv = [python or sys.executable, "-m", "onboard", "--id", agent_id]
    for name, value in options.items():
        if value is None or value is False:
            continue
        flag = "--" + name.replace("_", "-")
        argv += [flag] if value is True else [flag, str(value)]
    return argv


async def run_agent(opts: AgentOptions, *, autopilot: AutopilotPort | None = None) -> int:
    """Run one companion until mission over (exit 0) or a signal; for `acw agent` and tests."""
    agent = Agent(opts, autopilot=autopilot)
    loop = asyncio.get_running_loop()
    # MAVSDK's asyncio wrappers run blocking calls on the loop's default executor; one stuck in a
    # silent vehicle must not hold the loop's shutdown (asyncio.run joins that executor).
    loop.set_default_executor(UnjoinedExecutor(thread_name_prefix="mavsdk"))
    for sig, code in ((signal.SIGTERM, 143), (signal.SIGINT, 130)):
        try:
            loop.add_signal_handler(sig, agent.request_stop, code)
        except (NotImplementedError, RuntimeError):
            pass
    return await agent.run()
