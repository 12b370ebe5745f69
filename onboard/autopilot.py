"""The autopilot adapter: PX4 through MAVSDK (the `mavsdk` 4.x native binding, public asyncio API).

MAVSDK 4.x runs MAVSDK's C++ core inside this process (no separate mavsdk_server, hence
no gRPC port): each companion owns its own MAVSDK instance and its own udpin socket.
Only MAVSDK's public asyncio wrappers are used (`mavsdk.asyncio`: Mavsdk, System and the
ActionAsync, TelemetryAsync, ParamAsync, MavlinkDirectAsync plugins). Telemetry arrives as
async subscriptions consumed by tasks of this loop and stored in plain attributes the nodes
read (local ENU, converted with the world origin).

Commands go out one at a time, in the order the tree issued them, even when a halted node's
coroutine is cancelled half-way: each command waits for its predecessor (bounded by the
predecessor's own time-out). Every call has a time-out and ends as a FlightError naming the
command and the reason; nothing here waits on MAVSDK without one (docs/companion.md,
"Time-outs and the watchdog"):

- MAVSDK retransmits a command itself and gives up after a few seconds; a call that is still
  not back after COMMAND_TIMEOUT wall seconds has a stuck MAVSDK worker, so the autopilot
  link is declared failed (`link_failed`) and later calls are refused at once.
- A watchdog declares the link failed when no position arrives for TELEMETRY_STALE wall
  seconds while MAVSDK still calls the vehicle connected (frozen telemetry), and clears it
  when positions come back.

Positions are DO_REPOSITION as COMMAND_INT in MAV_FRAME_GLOBAL_INT (frame 5, AMSL altitude),
the frame every PX4 accepts, through MavlinkDirect (MAVSDK's `goto_location` sends frame 0,
which current PX4 refuses).

Nothing here is stub-specific: the same class flies a real PX4 SITL (docs/companion.md).
"""

from __future__ import annotations

import asyncio
import json
import math
import threading
import time
from collections.abc import AsyncIterator, Awaitable, Callable
from typing import Any

from acw.geometry import GeoOrigin, Vec3
from onboard.ports import FlightError

try:  # imported lazily by tests that only use the fake
    from mavsdk import ComponentType, LogLevel, MavsdkError, log_subscribe
    from mavsdk.asyncio import Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync, MavlinkMessage
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import FlightMode, LandedState, TelemetryAsync
except ImportError:  # pragma: no cover - mavsdk is a declared dependency
    Mavsdk = None  # type: ignore[assignment,misc]

# Flight modes the companion never commands: seeing one means PX4's own failsafe took over.
FAILSAFE_MODES = {"RETURN_TO_LAUNCH"}
# PX4's default BAT_CRIT_THR, used when the parameter cannot be read.
DEFAULT_CRITICAL_LEVEL = 0.07
# Wall seconds close() waits for MAVSDK to release its threads and socket.
CLOSE_TIMEOUT = 5.0
# Wall seconds a command may take. MAVSDK retransmits and reports its own time-out within a
# few seconds; a call not back after this has a stuck MAVSDK worker: the link is failed.
COMMAND_TIMEOUT = 20.0
# Wall seconds for a parameter read or write (optional parameters: a miss is a warning).
PARAM_TIMEOUT = 10.0
# Wall seconds without a position update, while connected, after which telemetry is frozen.
TELEMETRY_STALE = 5.0
# Wall seconds between two watchdog checks.
WATCHDOG_PERIOD = 0.5

# MAVLink numbers of the raw DO_REPOSITION (common.xml).
MAV_CMD_DO_REPOSITION = 192
MAV_FRAME_GLOBAL_INT = 5
MAV_DO_REPOSITION_FLAGS_CHANGE_MODE = 1
MAV_RESULT_NAMES = {0: "ACCEPTED", 1: "TEMPORARILY_REJECTED", 2: "DENIED", 3: "UNSUPPORTED", 4: "FAILED",
                    5: "IN_PROGRESS", 6: "CANCELLED", 7: "COMMAND_LONG_ONLY", 8: "COMMAND_INT_ONLY",
                    9: "UNSUPPORTED_MAV_FRAME"}


def reposition_fields(target_system: int, lat: float, lon: float, alt_amsl: float) -> dict[str, Any]:
    """COMMAND_INT fields of DO_REPOSITION to lat/lon (degrees) at alt_amsl metres AMSL: frame 5,
    default ground speed (param1 -1), switch to the reposition mode (param2), keep the yaw
    (param4 NaN — JSON has no NaN: MavlinkDirect turns null into a NaN float field)."""
    return {
        "target_system": target_system, "target_component": 1, "frame": MAV_FRAME_GLOBAL_INT,
        "command": MAV_CMD_DO_REPOSITION, "current": 0, "autocontinue": 0,
        "param1": -1.0, "param2": float(MAV_DO_REPOSITION_FLAGS_CHANGE_MODE), "param3": 0.0, "param4": None,
        "x": int(round(lat * 1e7)), "y": int(round(lon * 1e7)), "z": float(alt_amsl),
    }


def ack_result(fields_json: str) -> int:
    """MAV_RESULT of a COMMAND_ACK as MavlinkDirect returns it (-1 when unreadable)."""
    try:
        return int(json.loads(fields_json).get("result", -1))
    except (ValueError, TypeError, AttributeError):
        return -1


def _retrieve(fut: asyncio.Future[Any]) -> None:
    if not fut.cancelled():
        fut.exception()


def result_name(result: int) -> str:
    return MAV_RESULT_NAMES.get(result, f"MAV_RESULT {result}")


class MavsdkAutopilot:
    """Implements onboard.ports.AutopilotPort over MAVSDK."""

    def __init__(self, url: str, origin: GeoOrigin, *, on_event: Callable[[str, dict[str, Any]], None] | None = None,
                 command_timeout: float = COMMAND_TIMEOUT, telemetry_stale: float = TELEMETRY_STALE) -> None:
        self.url = url
        self.origin = origin
        self.on_event = on_event or (lambda name, fields: None)
        self.command_timeout = command_timeout
        self.telemetry_stale = telemetry_stale
        self.position: Vec3 | None = None
        self.battery: float | None = None
        self.in_air = False
        self.armed = False
        self.connected = False  # MAVSDK sees the vehicle and the link has not failed
        self.failsafe = ""  # the episode's reason, stable until the vehicle is landed and disarmed
        self.link_failed = ""  # why the autopilot link is unusable (stuck MAVSDK call, frozen telemetry)
        self.flight_mode = ""
        self.landed_state = ""
        self.health_ok = False
        self.sysid = 0
        # PX4's BAT_CRIT_THR (read at connect): at or below it PX4's own failsafe owns the vehicle.
        self.critical_level = DEFAULT_CRITICAL_LEVEL
        self._landing_commanded = False
        self._mavsdk: Any = None
        self._system: Any = None
        self._action: Any = None
        self._telemetry: Any = None
        self._param: Any = None
        self._direct: Any = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._last: asyncio.Future[Any] | None = None  # the last command (the next one waits for it)
        self._tasks: list[asyncio.Task[None]] = []
        self._mavsdk_up = False  # MAVSDK's own is-connected
        self._position_wall = 0.0  # wall time of the last position update
        self._stuck: str = ""  # the command whose MAVSDK call has not come back
        self._takeoff_alt: float | None = None
        self._payload_param = True  # False once the autopilot turned SIM_PAYLOAD_KG down (a real PX4)

    # -- connection ----------------------------------------------------------------

    async def connect(self, timeout: float | None = None, *, log: Callable[[str], None] | None = None) -> None:
        """Open the MAVSDK connection and wait for the autopilot's heartbeat."""
        if Mavsdk is None:
            raise FlightError("the mavsdk package is not installed")
        self._loop = asyncio.get_running_loop()
        log_subscribe(self._on_mavsdk_log)
        config = Configuration.create_with_component_type(ComponentType.COMPANION_COMPUTER)
        self._mavsdk = Mavsdk(config)
        try:
            await asyncio.wait_for(self._mavsdk.add_any_connection(self.url), PARAM_TIMEOUT)
        except Exception as e:
            raise FlightError(f"cannot open {self.url}: {e or type(e).__name__}") from None
        deadline = None if timeout is None else time.monotonic() + timeout
        while True:
            wait = 5.0 if deadline is None else max(0.1, min(5.0, deadline - time.monotonic()))
            system = await self._mavsdk.first_autopilot(timeout_s=wait)
            if system is not None:
                break
            if deadline is not None and time.monotonic() > deadline:
                raise FlightError(f"no autopilot on {self.url}")
            if log:
                log(f"Waiting for the autopilot on {self.url}...")
        self._system = system
        self.sysid = await system.get_system_id()
        self._action = ActionAsync(system)
        self._telemetry = TelemetryAsync(system)
        self._param = ParamAsync(system)
        self._direct = MavlinkDirectAsync(system)
        self._mavsdk_up = True
        self._position_wall = time.monotonic()
        self._update_connected()
        t = self._telemetry
        for stream, fn in ((t.subscribe_position(), self._on_position), (t.subscribe_battery(), self._on_battery),
                           (t.subscribe_in_air(), self._on_in_air), (t.subscribe_armed(), self._on_armed),
                           (t.subscribe_flight_mode(), self._on_flight_mode),
                           (t.subscribe_landed_state(), self._on_landed_state),
                           (t.subscribe_health(), self._on_health), (system.is_connected_state(), self._on_connected)):
            self._tasks.append(asyncio.ensure_future(self._consume(stream, fn)))
        self._tasks.append(asyncio.ensure_future(self._watchdog()))
        await self._read_critical_level()

    async def _consume(self, stream: AsyncIterator[Any], fn: Callable[[Any], None]) -> None:
        """One telemetry subscription: every update to its handler; a bad update is journaled."""
        try:
            async for value in stream:
                try:
                    fn(value)
                except Exception as e:  # noqa: BLE001 - one bad sample must not end the stream
                    self._emit("autopilot_error", error=f"telemetry: {type(e).__name__}: {e}")
        except asyncio.CancelledError:
            raise
        except Exception as e:  # noqa: BLE001 - MAVSDK released: the stream ends
            self._emit("autopilot_error", error=f"telemetry stream ended: {type(e).__name__}: {e}")

    async def _read_critical_level(self) -> None:
        """Best effort: PX4 (and the stub) have BAT_CRIT_THR; keep the default otherwise."""
        try:
            value = await asyncio.wait_for(self._param.get_param_float("BAT_CRIT_THR"), PARAM_TIMEOUT)
            if math.isfinite(value) and 0.0 <= value < 0.5:
                self.critical_level = float(value)
        except Exception as e:  # noqa: BLE001 - a missing parameter is not an error
            self._param_missing("BAT_CRIT_THR", e, f"using {DEFAULT_CRITICAL_LEVEL:.0%}")

    def _param_missing(self, name: str, e: BaseException, consequence: str) -> None:
        error = "timed out" if isinstance(e, TimeoutError) else (str(e) or type(e).__name__)
        self._emit("param_unavailable", name=name, error=error, consequence=consequence)

    async def wait_ready(self, timeout: float = 60.0) -> None:
        """Wait for position, battery and PX4's armable health (global position and home)."""
        deadline = time.monotonic() + timeout
        while not (self.health_ok and self.position is not None and self.battery is not None):
            if time.monotonic() > deadline:
                raise FlightError("autopilot not ready (no position, battery or health)")
            await asyncio.sleep(0.1)

    def close(self) -> None:
        """Release MAVSDK (its threads and socket); bounded, never waits on a stuck call."""
        for task in self._tasks:
            task.cancel()
        self._tasks.clear()
        m, self._mavsdk = self._mavsdk, None
        self._mavsdk_up = False
        self._update_connected()
        if m is not None:
            # On a daemon thread, waited for a bounded time: a vehicle that stopped answering
            # must not keep the companion from exiting.
            done = threading.Thread(target=self._destroy, args=(m,), name="mavsdk-destroy", daemon=True)
            done.start()
            done.join(CLOSE_TIMEOUT)

    @staticmethod
    def _destroy(m: Any) -> None:
        try:
            m.destroy()
        except Exception:
            pass

    def _on_mavsdk_log(self, level: Any, message: str, file: str | None, line: int) -> bool:
        """MAVSDK's own log: warnings and errors go to the journal, nothing to the console."""
        if level >= LogLevel.WARN:
            self._emit("mavsdk_log", level=LogLevel(level).name.lower(), message=message)
        return True

    # -- link health ---------------------------------------------------------------

    def _update_connected(self) -> None:
        self.connected = self._mavsdk_up and not self.link_failed

    def _fail_link(self, reason: str) -> None:
        if not self.link_failed:
            self.link_failed = reason
            self._update_connected()
            self._emit("autopilot_link_failed", reason=reason)

    def _link_recovered(self, what: str) -> None:
        if self.link_failed:
            self._emit("autopilot_link_recovered", was=self.link_failed, by=what)
            self.link_failed = ""
            self._update_connected()

    async def _watchdog(self) -> None:
        """Frozen telemetry: MAVSDK connected, yet no position for `telemetry_stale` wall s."""
        while True:
            await asyncio.sleep(WATCHDOG_PERIOD)
            silent = time.monotonic() - self._position_wall
            if self._mavsdk_up and silent > self.telemetry_stale and not self.link_failed:
                self._emit("telemetry_frozen", silent=round(silent, 1))
                self._fail_link(f"telemetry frozen (no position for {self.telemetry_stale:.0f} s)")

    # -- telemetry handlers (this loop; plain attribute writes) --------------------

    def _on_position(self, p: Any) -> None:
        self._position_wall = time.monotonic()
        if self.link_failed.startswith("telemetry frozen"):
            self._link_recovered("position")
        if math.isfinite(p.latitude_deg) and math.isfinite(p.longitude_deg) and math.isfinite(p.absolute_altitude_m):
            self.position = self.origin.to_enu(p.latitude_deg, p.longitude_deg, p.absolute_altitude_m)

    def _on_battery(self, b: Any) -> None:
        if math.isfinite(b.remaining_percent):
            self.battery = max(0.0, min(1.0, b.remaining_percent / 100.0))
            if self.battery <= self.critical_level and (self.armed or self.in_air):
                # PX4 lands on critical battery on its own: one episode, one stable reason.
                self._start_failsafe(f"battery critical (at or below {self.critical_level:.0%})", mode="")

    def _on_in_air(self, v: bool) -> None:
        self.in_air = bool(v)
        self._failsafe_done()

    def _on_armed(self, v: bool) -> None:
        self.armed = bool(v)
        self._failsafe_done()

    def _start_failsafe(self, reason: str, *, mode: str) -> None:
        """The vehicle's own failsafe took over: refuse commands until it is done (one event)."""
        if not self.failsafe:
            self.failsafe = reason
            self._emit("failsafe", reason=reason, mode=mode, battery=self.battery)

    def _failsafe_done(self) -> None:
        """Landed and disarmed: PX4's failsafe is done with the vehicle. Checked on both
        callbacks, since MAVSDK may report 'disarmed' before 'not in air'."""
        if not self.armed and not self.in_air and self.failsafe:
            self.failsafe = ""
            self._emit("failsafe_over")

    def _on_landed_state(self, s: Any) -> None:
        self.landed_state = s.name if isinstance(s, LandedState) else LandedState(s).name

    def _on_health(self, h: Any) -> None:
        self.health_ok = bool(h.is_global_position_ok and h.is_home_position_ok)

    def _on_connected(self, connected: bool) -> None:
        if self._mavsdk_up != bool(connected):
            self._mavsdk_up = bool(connected)
            self._position_wall = time.monotonic()  # the watchdog restarts with the link
            self._update_connected()
            self._emit("autopilot_connection", connected=self._mavsdk_up)

    def _on_flight_mode(self, m: Any) -> None:
        name = m.name if isinstance(m, FlightMode) else FlightMode(m).name
        if name == self.flight_mode:
            return
        self.flight_mode = name
        # PX4's own failsafe: RTL (never commanded here), or LAND that the companion did not ask for.
        if name in FAILSAFE_MODES or (name == "LAND" and not self._landing_commanded):
            self._start_failsafe(f"{name} mode", mode=name)
        self._emit("flight_mode", mode=name)

    def _emit(self, name: str, /, **fields: Any) -> None:  # positional: a field may be called `name`
        loop = self._loop
        if loop is None or loop.is_closed():
            return
        try:
            running = asyncio.get_running_loop()
        except RuntimeError:
            running = None
        if running is loop:
            self.on_event(name, fields)
        else:  # a MAVSDK thread (its log callback)
            loop.call_soon_threadsafe(self.on_event, name, fields)

    # -- commands ------------------------------------------------------------------

    async def _run(self, what: str, make: Callable[[], Awaitable[Any]], *, timeout: float | None = None) -> Any:
        """One command after its predecessor, within `timeout` wall s; FlightError on any failure."""
        if self._action is None:
            raise FlightError(f"{what}: not connected")
        if self.failsafe:
            raise FlightError(f"{what}: vehicle failsafe ({self.failsafe}), not fighting it")
        if self.link_failed:
            raise FlightError(f"{what}: autopilot link failed ({self.link_failed})")
        limit = self.command_timeout if timeout is None else timeout
        prev = self._last
        task = asyncio.ensure_future(self._after(prev, what, make, limit))
        task.add_done_callback(_retrieve)  # a halted caller may never read it
        self._last = task
        try:
            return await asyncio.shield(task)
        except FlightError:
            raise
        except TimeoutError:
            raise FlightError(f"{what}: no answer within {limit:.0f} s") from None
        except MavsdkError as e:
            result = getattr(e, "result", None)
            raise FlightError(f"{what}: {getattr(result, 'name', None) or e}") from None
        except Exception as e:  # noqa: BLE001 - any other failure of the binding is a flight failure
            raise FlightError(f"{what}: {type(e).__name__}: {e}") from None

    async def _after(self, prev: asyncio.Future[Any] | None, what: str, make: Callable[[], Awaitable[Any]],
                     limit: float) -> Any:
        """Wait for the previous command (it is bounded by its own time-out), then send this one."""
        if prev is not None and not prev.done():
            await asyncio.wait({prev})
        if self.link_failed:
            raise FlightError(f"{what}: autopilot link failed ({self.link_failed})")
        if self.failsafe:
            raise FlightError(f"{what}: vehicle failsafe ({self.failsafe}), not fighting it")
        call = asyncio.ensure_future(make())
        try:
            return await asyncio.wait_for(asyncio.shield(call), limit)
        except TimeoutError:
            # MAVSDK gives up on its own long before this: its worker is stuck. Declare the
            # link failed now; if the call ever returns, the link is usable again.
            self._stuck = what
            self._fail_link(f"MAVSDK call '{what}' stuck for {limit:.0f} s")
            call.add_done_callback(lambda f: self._unstuck(f, what))
            raise

    def _unstuck(self, call: asyncio.Future[Any], what: str) -> None:
        _retrieve(call)  # the caller already got its time-out
        if self._stuck == what:
            self._stuck = ""
            if self.link_failed.startswith("MAVSDK call"):
                self._link_recovered(what)

    async def set_payload(self, kg: float) -> None:
        """Tell the stub the tool's mass (SIM_PAYLOAD_KG drains the battery per kg, as the shared
        energy model assumes). A real PX4 has no such parameter: tried once, then left alone."""
        if self._param is None or not self._payload_param:
            return
        try:
            await asyncio.wait_for(asyncio.shield(self._param.set_param_float("SIM_PAYLOAD_KG", float(kg))),
                                   PARAM_TIMEOUT)
        except Exception as e:  # noqa: BLE001 - optional
            self._payload_param = False
            self._param_missing("SIM_PAYLOAD_KG", e, "payload mass not simulated")

    async def takeoff(self, altitude: float) -> None:
        """Arm and take off to `altitude` metres above home (PX4 Takeoff mode)."""
        self._landing_commanded = False
        if self._takeoff_alt != altitude:
            await self._run("set take-off altitude", lambda: self._action.set_takeoff_altitude(float(altitude)))
            self._takeoff_alt = altitude
        if not self.armed:
            await self._run("arm", lambda: self._action.arm())
        await self._run("take-off", lambda: self._action.takeoff())

    async def goto(self, target: Vec3) -> None:
        """Fly to a local ENU point: DO_REPOSITION, COMMAND_INT, MAV_FRAME_GLOBAL_INT, AMSL altitude."""
        self._landing_commanded = False
        lat, lon, alt = self.origin.to_geodetic(target)
        fields = reposition_fields(self.sysid, lat, lon, alt)
        await self._run("goto", lambda: self._command_int(fields))

    async def _command_int(self, fields: dict[str, Any]) -> None:
        """Send one COMMAND_INT and check the final COMMAND_ACK's MAV_RESULT."""
        msg = MavlinkMessage(message_name="COMMAND_INT", target_system_id=fields["target_system"],
                             target_component_id=fields["target_component"], fields_json=json.dumps(fields))
        ack = await self._direct.send_command(msg)
        result = ack_result(ack.fields_json)
        if result != 0:
            raise FlightError(f"goto: {result_name(result)}")

    async def land(self) -> None:
        self._landing_commanded = True
        await self._run("land", lambda: self._action.land())

    async def hold(self, timeout: float | None = None) -> None:
        await self._run("hold", lambda: self._action.hold(), timeout=timeout)

    async def disarm(self) -> None:
        await self._run("disarm", lambda: self._action.disarm())
