"""One simulated PX4 vehicle: flight modes, landed states, battery and failsafes.

Pure state machine (docs/design.md §2): commands return a MAV_RESULT, `step(dt, now)` advances
sim time, and what happened is queued in `events` (for the journal) and `texts` (for
STATUSTEXT). Positions are local ENU metres from the world origin; the ground is z = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from acw.energy import EnergyModel
from acw.geometry import Vec3, horizontal_distance
from acw.world import World
from sitl_stub import kinematics
from sitl_stub.battery import step_battery
from sitl_stub.params import BAT_MODE_NAMES, Params
from sitl_stub.profile import CURRENT, Px4Profile
from sitl_stub.px4 import Mode

ACCEPTED = mavlink.MAV_RESULT_ACCEPTED
DENIED = mavlink.MAV_RESULT_DENIED
REJECTED = mavlink.MAV_RESULT_TEMPORARILY_REJECTED
FAILED = mavlink.MAV_RESULT_FAILED

ON_GROUND = mavlink.MAV_LANDED_STATE_ON_GROUND
IN_AIR = mavlink.MAV_LANDED_STATE_IN_AIR
TAKING_OFF = mavlink.MAV_LANDED_STATE_TAKEOFF
LANDING = mavlink.MAV_LANDED_STATE_LANDING

AIRBORNE_Z = 0.3  # above this height a climb outside the Takeoff mode counts as in the air
MAX_RANGE = 10_000.0  # m: positions (setpoints, home, the vehicle) stay inside this box
GRAVITY = 9.81


@dataclass
class Setpoint:
    """An offboard setpoint: position and/or velocity (ENU), each axis optional (None)."""

    pos: tuple[float | None, float | None, float | None] = (None, None, None)
    vel: tuple[float | None, float | None, float | None] = (None, None, None)
    time: float = -math.inf


@dataclass
class SimVehicle:
    id: str
    sysid: int
    start: Vec3
    world: World = field(repr=False)
    energy: EnergyModel = field(default_factory=EnergyModel, repr=False)
    profile: Px4Profile = field(default=CURRENT, repr=False)  # which PX4's answers (sitl_stub.profile)
    # Boot as PX4 (sim seconds from start; the server sets PX4's 3 s and 10 s): HEARTBEAT says
    # UNINIT until uninit_until, and arming is refused until ready_at (health checks pending).
    uninit_until: float = 0.0
    ready_at: float = 0.0
    params: Params = field(init=False, repr=False)
    pos: list[float] = field(init=False)
    vel: list[float] = field(default_factory=lambda: [0.0, 0.0, 0.0])
    yaw: float = 0.0  # rad, NED convention (0 = north, clockwise)
    armed: bool = False
    mode: Mode = Mode.HOLD
    landed_state: int = ON_GROUND
    home: Vec3 = (0.0, 0.0, 0.0)
    target: list[float] | None = None  # Hold/reposition target (ENU)
    speed_override: float | None = None  # DO_CHANGE_SPEED / reposition ground speed
    setpoint: Setpoint = field(default_factory=Setpoint)
    level: float = 1.0
    dead: bool = False
    charging: bool = False
    current_a: float = 0.0
    # Clients stream setpoints at a wall-clock rate (MAVSDK: 20 Hz), so under --speedup K the
    # loss timeout is never shorter than this many sim seconds (the server sets 0.5 s × K).
    min_loss_time: float = 0.0
    stepped_at: float = 0.0  # sim time of the last step (the server steps idle vehicles less often)
    events: list[dict[str, Any]] = field(default_factory=list, repr=False)
    texts: list[tuple[int, str]] = field(default_factory=list, repr=False)
    home_changed: bool = False  # HOME_POSITION is sent at once when home moves (arming, DO_SET_HOME)
    geo_cache: dict[tuple[float, ...], tuple[float, float, float]] = field(default_factory=dict, repr=False)  # telemetry's geodetic positions
    _rtl_phase: str = ""
    _landed_at: float | None = None
    _armed_at: float | None = None
    _took_off: bool = False
    _low_warned: bool = False
    _crit_latched: bool = False
    _metres: float = 0.0
    _land_from: tuple[float, float, float] | None = None  # where the current LAND descent began
    # The charging pad the vehicle stands on (landed within SIM_BAT_PAD_R of it), None if
    # none; journaled as pad_arrived / pad_left when it changes (the server adds who else
    # stands there: sitl_stub.server, Stub.pads).
    standing_pad: str | None = None
    _pad_ground: bool | None = None  # on the ground when standing_pad was last decided

    def __post_init__(self) -> None:
        self.params = Params(self.energy)
        self.pos = list(self.start)
        self.home = (self.start[0], self.start[1], self.start[2])
        self.level = self.params["SIM_BAT_LEVEL"]
        self._update_pad()

    # ------------------------------------------------------------------ queries

    @property
    def in_air(self) -> bool:
        return self.landed_state != ON_GROUND

    @property
    def z(self) -> float:
        return self.pos[2]

    def on_pad(self) -> str | None:
        r = self.params["SIM_BAT_PAD_R"]
        for name, p in self.world.charging_pads.items():
            if horizontal_distance(self.pos, p) <= r and abs(self.pos[2] - p[2]) <= 0.3:
                return name
        return None

    def _update_pad(self, force: bool = False) -> None:
        """Decide standing_pad again when the vehicle touched down or lifted off (on the
        ground it does not move), or when `force`d (SIM_BAT_PAD_R changed); journal a change."""
        on_ground = self.landed_state == ON_GROUND
        if on_ground == self._pad_ground and not force:
            return
        self._pad_ground = on_ground
        pad = self.on_pad() if on_ground else None
        if pad == self.standing_pad:
            return
        if self.standing_pad is not None:
            self._event("pad_left", pad=self.standing_pad, sysid=self.sysid, pos=self._pos())
        self.standing_pad = pad
        if pad is not None:
            self._event("pad_arrived", pad=pad, sysid=self.sysid, pos=self._pos())

    def loss_time(self) -> float:
        return max(self.params["COM_OF_LOSS_T"], self.min_loss_time)

    def ready(self, now: float | None = None) -> bool:
        """Past PX4's boot-time health checks (arming is refused before)."""
        return (self.stepped_at if now is None else now) >= self.ready_at

    def armable(self) -> bool:
        return not self.dead and self.level >= self.params["BAT_CRIT_THR"] and self.ready()

    def _event(self, kind: str, **details: Any) -> None:
        self.events.append({"event": kind, "vehicle": self.id, **details})

    def _say(self, severity: int, text: str) -> None:
        self.texts.append((severity, text))  # long texts leave in chunks (telemetry.statustext)

    # ------------------------------------------------------------------ commands

    def arm(self, now: float, force: bool = False) -> int:
        if self.armed:
            return ACCEPTED  # idempotent: MAVSDK resends
        if self.dead:
            self._say(mavlink.MAV_SEVERITY_CRITICAL, "Arming denied: battery dead")
            return DENIED
        # PX4 refuses to arm while the battery warning is critical; the warning clears only 1 %
        # above the threshold (the latch's hysteresis), so a vehicle landed by the critical
        # failsafe cannot take off again at the threshold and fly on with the failsafe spent.
        if not force and (self.level < self.params["BAT_CRIT_THR"] or self._crit_latched):
            self._say(mavlink.MAV_SEVERITY_CRITICAL, "Arming denied: battery critically low")
            return DENIED
        if self.in_air:
            return DENIED
        if not force and not self.ready(now):
            self._say(mavlink.MAV_SEVERITY_CRITICAL, "Arming denied: Resolve system health failures first")
            return REJECTED
        self.armed = True
        self._armed_at, self._took_off = now, False
        self.home = (self.pos[0], self.pos[1], self.pos[2])  # PX4 resets home at every arming
        self.home_changed = True
        self._event("armed", pos=self._pos())
        self._say(mavlink.MAV_SEVERITY_INFO, "Armed by external command")
        return ACCEPTED

    def disarm(self, force: bool = False) -> int:
        if not self.armed:
            return ACCEPTED
        if self.in_air and not force:
            self._say(mavlink.MAV_SEVERITY_CRITICAL, "Disarming denied: not landed")
            return DENIED
        self._disarm("command" if not force else "forced")
        return ACCEPTED

    def _disarm(self, why: str) -> None:
        self.armed = False
        self._armed_at = None
        if self.profile.hold_after_landing and not self.in_air and self.mode in (Mode.LAND, Mode.RTL):
            self.target = None
            self._set_mode(Mode.HOLD)  # current PX4 shows Hold again once landed and disarmed
        self._event("disarmed", why=why, pos=self._pos())
        self._say(mavlink.MAV_SEVERITY_INFO, f"Disarmed ({why})")

    def takeoff(self, alt_rel: float | None = None) -> int:
        """Take off to alt_rel m above ground (None: MIS_TAKEOFF_ALT)."""
        if self.dead or (not self.armed and (self.in_air or not self.profile.takeoff_disarmed)):
            return DENIED
        # Current PX4 takes a takeoff while disarmed: mode Takeoff, which flies once armed.
        if self.in_air and self.mode is not Mode.TAKEOFF:
            return ACCEPTED  # PX4 ignores a takeoff in the air; a resend must not fail
        h = self.params["MIS_TAKEOFF_ALT"] if alt_rel is None or not math.isfinite(alt_rel) else alt_rel
        if h > self.params.spec("MIS_TAKEOFF_ALT").hi:
            return DENIED
        self._set_mode(Mode.TAKEOFF)
        self.target = [self.pos[0], self.pos[1], max(0.5, h)]
        return ACCEPTED

    def land(self) -> int:
        if self.dead:
            return DENIED
        self._set_mode(Mode.LAND)
        return ACCEPTED

    def hold(self) -> int:
        if self.dead:
            return DENIED
        if self.mode is not Mode.HOLD or self.target is None:
            self.target = list(self.pos) if self.in_air else None
        self._set_mode(Mode.HOLD)
        return ACCEPTED

    def rtl(self) -> int:
        if self.dead or not self.armed or not self.in_air:
            return DENIED
        if self.mode is not Mode.RTL:
            self._rtl_phase = "climb"
            self._set_mode(Mode.RTL)
        return ACCEPTED

    def offboard(self, now: float) -> int:
        if self.dead:
            return DENIED
        if now - self.setpoint.time > self.loss_time():
            self._say(mavlink.MAV_SEVERITY_WARNING, "Switching to Offboard denied: no setpoints")
            return REJECTED
        self._set_mode(Mode.OFFBOARD)
        return ACCEPTED

    def set_mode(self, mode: Mode, now: float) -> int:
        if mode is self.mode and mode is not Mode.HOLD:
            return ACCEPTED
        return {
            Mode.HOLD: self.hold,
            Mode.LAND: self.land,
            Mode.RTL: self.rtl,
            Mode.TAKEOFF: lambda: self.takeoff(None),
            Mode.OFFBOARD: lambda: self.offboard(now),
        }[mode]()

    def reposition(self, target: tuple[float | None, float | None, float | None], speed: float | None) -> int:
        """DO_REPOSITION to an ENU target (None axes keep the current value)."""
        if self.dead:
            return DENIED
        if not (self.armed and self.in_air):
            if not self.profile.reposition_on_ground or self.in_air:
                return DENIED
            # Current PX4 accepts it on the ground, even disarmed: mode Hold, nothing moves.
            self.target = None
            self._set_mode(Mode.HOLD)
            return ACCEPTED
        base = self.target if (self.mode is Mode.HOLD and self.target) else self.pos
        t = [b if c is None else float(c) for b, c in zip(base, target)]
        t[2] = max(0.5, t[2])  # never a reposition into the ground
        if not all(math.isfinite(c) for c in t):
            return DENIED
        self.target = t
        self.speed_override = speed if speed is not None and math.isfinite(speed) and speed > 0 else None
        self._set_mode(Mode.HOLD)
        return ACCEPTED

    def change_speed(self, speed: float) -> int:
        if not math.isfinite(speed):
            return DENIED
        self.speed_override = speed if speed > 0 else None
        return ACCEPTED

    def set_home(self, pos: Vec3 | None = None) -> int:
        p = pos if pos is not None else (self.pos[0], self.pos[1], self.pos[2])
        if not all(math.isfinite(c) and abs(c) <= MAX_RANGE for c in p):
            return DENIED
        self.home = (float(p[0]), float(p[1]), float(p[2]))
        self.home_changed = True
        return ACCEPTED

    def offboard_setpoint(self, sp: Setpoint) -> bool:
        """Take a setpoint unless an axis is absurd (PX4 would fly off; the sim stays sane)."""
        if any(c is not None and not (math.isfinite(c) and abs(c) <= MAX_RANGE) for c in sp.pos + sp.vel):
            return False
        self.setpoint = sp
        return True

    def _set_mode(self, mode: Mode) -> None:
        if mode is not self.mode:
            self._event("mode", mode=mode.name, was=self.mode.name)
            self.mode = mode

    # ------------------------------------------------------------------ parameters

    def set_param(self, name: str, value: float) -> float:
        """PARAM_SET with the faker's side effects; raises ParamError when refused."""
        v = self.params.set(name, value)
        if name == "SIM_BAT_LEVEL":
            self.level = v
            self._low_warned = self.level < self.params["BAT_LOW_THR"]
            self._crit_latched = self.level < self.params["BAT_CRIT_THR"]
            if self.dead and v > 0 and not self.in_air:
                self.dead = False
                self._event("revived", level=v)
                self._say(mavlink.MAV_SEVERITY_NOTICE, "Battery replaced: vehicle revived")
            elif v <= 0 and not self.dead:
                self._die()
        if name.startswith("SIM_"):
            shown = BAT_MODE_NAMES.get(int(v), v) if name == "SIM_BAT_MODE" else v
            self._event("param", name=name, value=shown)
        if name == "SIM_BAT_PAD_R":
            self._update_pad(force=True)  # a larger or smaller pad: standing on it or not
        return v

    # ------------------------------------------------------------------ simulation

    def step(self, dt: float, now: float) -> None:
        before = (self.pos[0], self.pos[1], self.pos[2])
        if self.dead:
            self._fall(dt)
        elif self.armed:
            self._fly(dt, now)
        self._metres = math.dist(before, self.pos)
        if self._metres > 1e-6 and math.hypot(self.vel[0], self.vel[1]) > 0.2:
            self.yaw = math.atan2(self.vel[0], self.vel[1])
        self._detect_landing(now)
        self._update_pad()
        self._auto_disarm(now)
        self._battery(dt)

    def _limits(self) -> tuple[float, float, float, float, float]:
        p = self.params
        vxy = self.speed_override or p["MPC_XY_CRUISE"]
        if self.mode is Mode.OFFBOARD:
            vxy = p["MPC_XY_VEL_MAX"]
        vxy = min(vxy, p["MPC_XY_VEL_MAX"])
        vdn = p["MPC_Z_VEL_MAX_DN"]
        if self.mode in (Mode.LAND, Mode.RTL) and self.landed_state == LANDING:
            vdn = p["MPC_LAND_SPEED"]
        return vxy, p["MPC_Z_VEL_MAX_UP"], vdn, p["MPC_ACC_HOR"], p["MPC_ACC_UP_MAX"]

    def _move_to(self, t: list[float] | tuple[float, float, float], dt: float) -> None:
        vxy, vup, vdn, axy, az = self._limits()
        (x, y), (vx, vy) = kinematics.approach_xy((self.pos[0], self.pos[1]), (self.vel[0], self.vel[1]), (t[0], t[1]), dt, vxy, axy)
        z, vz = kinematics.approach_z(self.pos[2], self.vel[2], t[2], dt, vup, vdn, az)
        self._set_state(x, y, z, vx, vy, vz)

    def _set_state(self, x: float, y: float, z: float, vx: float, vy: float, vz: float) -> None:
        x, y = max(-MAX_RANGE, min(MAX_RANGE, x)), max(-MAX_RANGE, min(MAX_RANGE, y))
        z = min(MAX_RANGE, z)
        if z <= 0.0:
            z, vz = 0.0, max(0.0, vz)
        self.pos[:] = (x, y, z)
        self.vel[:] = (vx, vy, vz)

    def _fly(self, dt: float, now: float) -> None:
        m = self.mode
        if m is not Mode.LAND:
            self._land_from = None
        if m is Mode.TAKEOFF and self.target:
            if self.landed_state == ON_GROUND:
                self.landed_state = TAKING_OFF
                self._took_off = True
                self._event("takeoff", pos=self._pos(), altitude=self.target[2])
            self._move_to(self.target, dt)
            if self.pos[2] >= self.target[2] - 0.05:
                self.landed_state = IN_AIR
                self.target = list(self.pos)
                self._set_mode(Mode.HOLD)
        elif m is Mode.HOLD:
            if self.in_air:
                self._move_to(self.target or self.pos, dt)
        elif m is Mode.LAND:
            if self.in_air:
                self.landed_state = LANDING
                self._move_to(self._land_target(), dt)
        elif m is Mode.RTL:
            self._fly_rtl(dt)
        elif m is Mode.OFFBOARD:
            self._fly_offboard(dt, now)
        # PX4 reports TAKEOFF only while the takeoff mode flies; a vehicle switched to
        # Offboard, Hold (a reposition) or RTL before MIS_TAKEOFF_ALT is simply in the air.
        if self.landed_state == TAKING_OFF and self.mode is not Mode.TAKEOFF and self.pos[2] >= AIRBORNE_Z:
            self.landed_state = IN_AIR

    def _land_target(self) -> tuple[float, float, float]:
        """Straight down; with SIM_LAND_DRIFT d the descent drifts east, d metres in all by
        touch-down (in proportion to the height lost), as a real vehicle drifts in wind."""
        drift = self.params["SIM_LAND_DRIFT"]
        if drift <= 0.0:
            return (self.pos[0], self.pos[1], -1.0)
        if self._land_from is None:
            self._land_from = (self.pos[0], self.pos[1], max(self.pos[2], 1e-3))
        x0, y0, z0 = self._land_from
        done = min(1.0, max(0.0, (z0 - self.pos[2]) / z0))
        return (x0 + drift * min(1.0, done + 0.1), y0, -1.0)

    def _fly_rtl(self, dt: float) -> None:
        if not self.in_air:
            return
        h = self.home
        cruise = max(self.pos[2], h[2] + self.params["RTL_RETURN_ALT"])
        if self._rtl_phase == "climb":
            if horizontal_distance(self.pos, h) < 1.0:
                self._rtl_phase = "descend"
            else:
                self._move_to((self.pos[0], self.pos[1], cruise), dt)
                if self.pos[2] >= cruise - 0.05:
                    self._rtl_phase = "return"
        elif self._rtl_phase == "return":
            self._move_to((h[0], h[1], self.pos[2]), dt)
            if horizontal_distance(self.pos, h) < 0.05:
                self._rtl_phase = "descend"
        else:
            self.landed_state = LANDING
            self._move_to((h[0], h[1], -1.0), dt)

    def _fly_offboard(self, dt: float, now: float) -> None:
        p = self.params
        if now - self.setpoint.time > self.loss_time():
            # PX4's loss-of-offboard failover (COM_OF_LOSS_T, COM_OBL_RC_ACT).
            act = int(p["COM_OBL_RC_ACT"])
            self._event("offboard_lost", action={3: "RTL", 4: "LAND"}.get(act, "HOLD"))
            self._say(mavlink.MAV_SEVERITY_WARNING, "Failsafe: offboard control lost")
            if act == 3 and self.in_air:
                self._rtl_phase = "climb"
                self._set_mode(Mode.RTL)
            elif act == 4:
                self._set_mode(Mode.LAND)
            else:
                self.target = list(self.pos) if self.in_air else None
                self._set_mode(Mode.HOLD)
            return
        sp = self.setpoint
        vxy, vup, vdn, axy, az = self._limits()
        x, y, z = self.pos
        vx, vy, vz = self.vel
        if sp.pos[0] is not None and sp.pos[1] is not None:
            (x, y), (vx, vy) = kinematics.approach_xy((x, y), (vx, vy), (sp.pos[0], sp.pos[1]), dt, vxy, axy)
        elif sp.vel[0] is not None and sp.vel[1] is not None:
            (x, y), (vx, vy) = kinematics.velocity_xy((x, y), (vx, vy), (sp.vel[0], sp.vel[1]), dt, vxy, axy)
        else:
            (x, y), (vx, vy) = kinematics.velocity_xy((x, y), (vx, vy), (0.0, 0.0), dt, vxy, axy)
        if sp.pos[2] is not None:
            z, vz = kinematics.approach_z(z, vz, sp.pos[2], dt, vup, vdn, az)
        elif sp.vel[2] is not None:
            z, vz = kinematics.velocity_z(z, vz, sp.vel[2], dt, vup, vdn, az)
        else:
            z, vz = kinematics.velocity_z(z, vz, 0.0, dt, vup, vdn, az)
        if not self.in_air and not (z > 0.0):
            return  # a setpoint at or below the ground does not lift off
        self._set_state(x, y, z, vx, vy, vz)
        if self.landed_state == ON_GROUND and self.pos[2] > 0.0:
            self.landed_state = TAKING_OFF
            self._took_off = True
            self._event("takeoff", pos=self._pos(), mode="OFFBOARD")

    def _fall(self, dt: float) -> None:
        if not self.in_air:
            self.vel[:] = (0.0, 0.0, 0.0)
            return
        vz = self.vel[2] - GRAVITY * dt
        self._set_state(self.pos[0] + self.vel[0] * dt, self.pos[1] + self.vel[1] * dt, self.pos[2] + vz * dt,
                        self.vel[0] * 0.98, self.vel[1] * 0.98, vz)

    def _detect_landing(self, now: float) -> None:
        if self.in_air and self.pos[2] <= 0.0 and self.vel[2] <= 0.0:
            self.landed_state = ON_GROUND
            self.vel[:] = (0.0, 0.0, 0.0)
            self._landed_at = now
            self._rtl_phase = ""
            self._land_from = None
            self._event("landed", pos=self._pos(), pad=self.on_pad(), crashed=self.dead)
            self._say(mavlink.MAV_SEVERITY_INFO, "Landing detected")

    def _auto_disarm(self, now: float) -> None:
        if not self.armed or self.in_air:
            return
        p = self.params
        if self._took_off and self._landed_at is not None:
            t = p["COM_DISARM_LAND"]
            if t >= 0 and now - self._landed_at >= t:
                self._disarm("auto after landing")
        elif not self._took_off and self._armed_at is not None:
            t = p["COM_DISARM_PRFLT"]
            if t >= 0 and now - self._armed_at >= t:
                self._disarm("auto, no takeoff")

    def _battery(self, dt: float) -> None:
        p = self.params
        if self.dead:  # a dead battery stays dead until SIM_BAT_LEVEL replaces it
            self.charging, self.current_a = False, 0.0
            return
        if not self.in_air and (self.armed or self.level >= 1.0):
            # On the ground and nothing to charge: the level cannot change (fast path: most
            # vehicles of a big fleet sit on their pads).
            self.charging, self.current_a = False, 0.3 if self.armed else 0.1
            return
        self.level, b = step_battery(
            p, self.level, dt, in_air=self.in_air and not self.dead, metres=self._metres,
            landed_disarmed=not self.in_air and not self.armed, on_pad=self.on_pad() is not None,
        )
        self.charging = b.charged > 0
        self.current_a = (15.0 + 10.0 * math.hypot(*self.vel[:2]) if self.in_air else (0.3 if self.armed else 0.1))
        p.put("SIM_BAT_LEVEL", self.level)
        if self.level < p["BAT_LOW_THR"] and not self._low_warned:
            self._low_warned = True
            self._event("battery_low", level=round(self.level, 4))
            self._say(mavlink.MAV_SEVERITY_WARNING, "Low battery level! Return advised")
        elif self.level >= p["BAT_LOW_THR"] + 0.01:
            self._low_warned = False
        if self.level <= 0.0:
            self._die()
        elif self.level < p["BAT_CRIT_THR"]:
            if not self._crit_latched:
                self._crit_latched = True
                self._event("battery_critical", level=round(self.level, 4), action="LAND" if self.in_air else "none")
                self._say(mavlink.MAV_SEVERITY_CRITICAL, "Critical battery level! Landing")
                if self.in_air and self.mode is not Mode.LAND:
                    self._set_mode(Mode.LAND)
        elif self.level >= p["BAT_CRIT_THR"] + 0.01:
            self._crit_latched = False

    def _die(self) -> None:
        self.dead = True
        self.level = 0.0
        self.params.put("SIM_BAT_LEVEL", 0.0)
        self._event("battery_dead", pos=self._pos(), in_air=self.in_air)
        self._say(mavlink.MAV_SEVERITY_EMERGENCY, "Battery depleted: vehicle dead")
        if self.armed:
            self._disarm("battery dead")

    def _pos(self) -> list[float]:
        return [round(c, 3) for c in self.pos]

    def system_status(self) -> int:
        if self.dead:
            return mavlink.MAV_STATE_EMERGENCY
        if self.stepped_at < self.uninit_until:
            return mavlink.MAV_STATE_UNINIT  # PX4 boots UNINIT, then STANDBY
        if self._crit_latched:
            return mavlink.MAV_STATE_CRITICAL
        return mavlink.MAV_STATE_ACTIVE if self.armed else mavlink.MAV_STATE_STANDBY
