"""The autopilot adapter: PX4 through MAVSDK (the `mavsdk` 4.x native binding).

MAVSDK 4.x runs MAVSDK's C++ core inside this process (no separate mavsdk_server, hence
no gRPC port): each companion owns its own MAVSDK instance and its own udpin socket.
Commands are blocking MAVSDK calls; they run one at a time on a single worker thread, so
they reach the vehicle in the order the tree issued them even when a halted node's
coroutine is cancelled half-way. Telemetry arrives on MAVSDK's threads and is stored in
plain attributes the nodes read (local ENU, converted with the world origin).

Nothing here is stub-specific: the same class flies a real PX4 SITL (docs/companion.md).
"""

from __future__ import annotations

import asyncio
import math
import threading
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from typing import Any

from acw.geometry import GeoOrigin, Vec3
from onboard.ports import FlightError

try:  # imported lazily by tests that only use the fake
    from mavsdk import ComponentType, Configuration, LogLevel, log_subscribe
    from mavsdk.asyncio import Mavsdk
    from mavsdk.plugins.action import Action, ActionError
    from mavsdk.plugins.param import Param
    from mavsdk.plugins.telemetry import FlightMode, LandedState, Telemetry
except ImportError:  # pragma: no cover - mavsdk is a declared dependency
    Mavsdk = None  # type: ignore[assignment,misc]

# Flight modes the companion never commands: seeing one means PX4's own failsafe took over.
FAILSAFE_MODES = {"RETURN_TO_LAUNCH"}
# PX4's default BAT_CRIT_THR, used when the parameter cannot be read.
DEFAULT_CRITICAL_LEVEL = 0.07
# Wall seconds close() waits for MAVSDK to release its threads and socket.
CLOSE_TIMEOUT = 5.0


class MavsdkAutopilot:
    """Implements onboard.ports.AutopilotPort over MAVSDK."""

    def __init__(self, url: str, origin: GeoOrigin, *, on_event: Callable[[str, dict[str, Any]], None] | None = None) -> None:
        self.url = url
        self.origin = origin
        self.on_event = on_event or (lambda name, fields: None)
        self.position: Vec3 | None = None
        self.battery: float | None = None
        self.in_air = False
        self.armed = False
        self.connected = False
        self.failsafe = ""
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
        self._loop: asyncio.AbstractEventLoop | None = None
        self._cmd = ThreadPoolExecutor(max_workers=1, thread_name_prefix="mavsdk-cmd")
        self._takeoff_alt: float | None = None
        self._param: Any = None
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
            await self._mavsdk.add_any_connection(self.url)
        except Exception as e:
            raise FlightError(f"cannot open {self.url}: {e}") from None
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
        raw = system._system
        self.sysid = raw.get_system_id()
        self._action = Action(raw)
        self._telemetry = Telemetry(raw)
        self.connected = True
        t = self._telemetry
        t.subscribe_position(self._on_position)
        t.subscribe_battery(self._on_battery)
        t.subscribe_in_air(self._on_in_air)
        t.subscribe_armed(self._on_armed)
        t.subscribe_flight_mode(self._on_flight_mode)
        t.subscribe_landed_state(self._on_landed_state)
        t.subscribe_health(self._on_health)
        raw.subscribe_is_connected(self._on_connected)
        await self._read_critical_level(raw)

    async def _read_critical_level(self, raw: Any) -> None:
        """Best effort: PX4 (and the stub) have BAT_CRIT_THR; keep the default otherwise."""
        loop = asyncio.get_running_loop()
        try:
            param = self._param = Param(raw)
            value = await asyncio.wait_for(loop.run_in_executor(self._cmd, param.get_param_float, "BAT_CRIT_THR"), 5.0)
            if math.isfinite(value) and 0.0 <= value < 0.5:
                self.critical_level = float(value)
        except Exception as e:  # noqa: BLE001 - a missing parameter is not an error
            self._emit("param_unavailable", name="BAT_CRIT_THR", error=str(e))

    async def wait_ready(self, timeout: float = 60.0) -> None:
        """Wait for position, battery and PX4's armable health (global position and home)."""
        deadline = time.monotonic() + timeout
        while not (self.health_ok and self.position is not None and self.battery is not None):
            if time.monotonic() > deadline:
                raise FlightError("autopilot not ready (no position, battery or health)")
            await asyncio.sleep(0.1)

    def close(self) -> None:
        """Release MAVSDK (its threads and socket)."""
        m, self._mavsdk = self._mavsdk, None
        self._cmd.shutdown(wait=False, cancel_futures=True)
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

    # -- telemetry callbacks (MAVSDK threads; plain attribute writes) ---------------

    def _on_position(self, p: Any, _ud: Any = None) -> None:
        if math.isfinite(p.latitude_deg) and math.isfinite(p.longitude_deg) and math.isfinite(p.absolute_altitude_m):
            self.position = self.origin.to_enu(p.latitude_deg, p.longitude_deg, p.absolute_altitude_m)

    def _on_battery(self, b: Any, _ud: Any = None) -> None:
        if math.isfinite(b.remaining_percent):
            self.battery = max(0.0, min(1.0, b.remaining_percent / 100.0))

    def _on_in_air(self, v: bool, _ud: Any = None) -> None:
        self.in_air = bool(v)
        self._failsafe_done()

    def _on_armed(self, v: bool, _ud: Any = None) -> None:
        self.armed = bool(v)
        self._failsafe_done()

    def _failsafe_done(self) -> None:
        """Landed and disarmed: PX4's failsafe is done with the vehicle. Checked on both
        callbacks, since MAVSDK may report 'disarmed' before 'not in air'."""
        if not self.armed and not self.in_air and self.failsafe:
            self.failsafe = ""
            self._emit("failsafe_over")

    def _on_landed_state(self, s: Any, _ud: Any = None) -> None:
        self.landed_state = LandedState(s).name if not isinstance(s, LandedState) else s.name

    def _on_health(self, h: Any, _ud: Any = None) -> None:
        self.health_ok = bool(h.is_global_position_ok and h.is_home_position_ok)

    def _on_connected(self, connected: bool, _ud: Any = None) -> None:
        if self.connected != bool(connected):
            self.connected = bool(connected)
            self._emit("autopilot_connection", connected=self.connected)

    def _on_flight_mode(self, m: Any, _ud: Any = None) -> None:
        name = m.name if isinstance(m, FlightMode) else FlightMode(m).name
        if name == self.flight_mode:
            return
        self.flight_mode = name
        # PX4's own failsafe: RTL (never commanded here), or LAND that the companion did not ask for.
        if name in FAILSAFE_MODES or (name == "LAND" and not self._landing_commanded):
            self.failsafe = f"{name} mode ({self._battery_text()})"
            self._emit("failsafe", mode=name, battery=self.battery)
        self._emit("flight_mode", mode=name)

    def _battery_text(self) -> str:
        return "battery unknown" if self.battery is None else f"battery {self.battery:.0%}"

    def _emit(self, name: str, /, **fields: Any) -> None:  # positional: a field may be called `name`
        loop = self._loop
        if loop is not None and not loop.is_closed():
            loop.call_soon_threadsafe(self.on_event, name, fields)

    # -- commands ------------------------------------------------------------------

    async def _run(self, what: str, fn: Callable[[], Any]) -> Any:
        if self._action is None:
            raise FlightError(f"{what}: not connected")
        if self.failsafe:
            raise FlightError(f"{what}: vehicle failsafe ({self.failsafe}), not fighting it")
        loop = asyncio.get_running_loop()
        fut = loop.run_in_executor(self._cmd, fn)
        try:
            return await asyncio.shield(fut)
        except ActionError as e:
            raise FlightError(f"{what}: {e.result.name}") from None
        except RuntimeError as e:
            raise FlightError(f"{what}: {e}") from None

    async def set_payload(self, kg: float) -> None:
        """Tell the stub the tool's mass (SIM_PAYLOAD_KG drains the battery per kg, as the shared
        energy model assumes). A real PX4 has no such parameter: tried once, then left alone."""
        if self._param is None or not self._payload_param:
            return
        loop = asyncio.get_running_loop()
        try:
            await asyncio.wait_for(asyncio.shield(loop.run_in_executor(
                self._cmd, self._param.set_param_float, "SIM_PAYLOAD_KG", float(kg))), 5.0)
        except Exception as e:  # noqa: BLE001 - optional
            self._payload_param = False
            self._emit("param_unavailable", name="SIM_PAYLOAD_KG", error=str(e))

    async def takeoff(self, altitude: float) -> None:
        """Arm and take off to `altitude` metres above home (PX4 Takeoff mode)."""
        self._landing_commanded = False
        if self._takeoff_alt != altitude:
            await self._run("set take-off altitude", lambda: self._action.set_takeoff_altitude(float(altitude)))
            self._takeoff_alt = altitude
        if not self.armed:
            await self._run("arm", self._action.arm)
        await self._run("take-off", self._action.takeoff)

    async def goto(self, target: Vec3) -> None:
        """Fly to a local ENU point (DO_REPOSITION through goto_location; AMSL altitude)."""
        self._landing_commanded = False
        lat, lon, alt = self.origin.to_geodetic(target)
        await self._run("goto", lambda: self._action.goto_location(lat, lon, alt, float("nan")))

    async def land(self) -> None:
        self._landing_commanded = True
        await self._run("land", self._action.land)

    async def hold(self) -> None:
        await self._run("hold", self._action.hold)

    async def disarm(self) -> None:
        await self._run("disarm", self._action.disarm)
