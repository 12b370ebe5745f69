"""The MAVLink side of one simulated vehicle: its two links, streams, and message handlers.

docs/design.md §2: sysid i+1, autopilot compid 1; the GCS link (signed) and the API/offboard link
(unsigned, where MAVSDK connects). Commands, parameters and offboard setpoints from
either link act on the same SimVehicle.
"""

from __future__ import annotations

import logging
import math
import struct
import time
from collections.abc import Callable

from pymavlink.dialects.v20 import common as mavlink

from acw.geometry import GeoOrigin
from acw.simparams import CMD_FAULT_DENY, CMD_FAULT_NONE, CMD_FAULT_SILENT, FLIGHT_COMMANDS, SIM_CMD_FAULT
from acw.world import World
from sitl_stub import commands
from sitl_stub import telemetry as tm
from sitl_stub import telemetry_extra as tx
from sitl_stub.link import Addr, Link, LinkFault
from sitl_stub.params import ParamError
from sitl_stub.streams import Streams, default_intervals
from sitl_stub.vehicle import Setpoint, SimVehicle

log = logging.getLogger("acw.sitl")
M = mavlink
INT_TYPES = {M.MAV_PARAM_TYPE_INT8, M.MAV_PARAM_TYPE_INT16, M.MAV_PARAM_TYPE_INT32,
             M.MAV_PARAM_TYPE_UINT8, M.MAV_PARAM_TYPE_UINT16, M.MAV_PARAM_TYPE_UINT32}
LINK_BITS = {"gcs": 1, "api": 2}


def _text(x) -> str:
    if isinstance(x, (bytes, bytearray)):
        x = x.split(b"\0", 1)[0].decode("ascii", "replace")
    return str(x).split("\0", 1)[0]


class Autopilot:
    def __init__(self, vehicle: SimVehicle, world: World, now: Callable[[], float], instance: int,
                 speedup: float = 1.0, rates: str = "light") -> None:
        self.vehicle = vehicle
        self.speedup = speedup
        self.world = world
        self.origin: GeoOrigin = world.origin
        self.now = now
        self.links: dict[str, Link] = {}
        phase = (instance * 0.137) % 1.0
        hz = vehicle.profile.status_hz
        self.streams = {name: Streams(now(), phase, default_intervals(rates, name, hz)) for name in ("gcs", "api")}
        self._text_id = 0  # STATUSTEXT id of the last chunked text
        self.cut_until: float | None = None
        self.on_event: Callable[[dict], None] = lambda e: None
        self._cache: dict[int, object] = {}

    def add_link(self, link: Link) -> None:
        self.links[link.name] = link
        self._apply_faults()

    # ------------------------------------------------------------------ output

    def say(self, severity: int, text: str) -> None:
        self.vehicle.texts.append((severity, text))

    def broadcast(self, msg) -> None:
        for link in self.links.values():
            link.send(msg)

    def _build(self, mid: int):
        v, now = self.vehicle, self.now()
        boot_ms = int(now * 1000) & 0xFFFFFFFF
        usec = int(now * 1e6)
        if mid == M.MAVLINK_MSG_ID_HEARTBEAT:
            return tm.heartbeat(v)
        if mid == M.MAVLINK_MSG_ID_SYS_STATUS:
            return tm.sys_status(v)
        if mid == M.MAVLINK_MSG_ID_BATTERY_STATUS:
            return tm.battery_status(v)
        if mid == M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE:
            return tm.extended_sys_state(v)
        if mid == M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT:
            return tm.global_position_int(v, self.origin, boot_ms)
        if mid == M.MAVLINK_MSG_ID_LOCAL_POSITION_NED:
            return tm.local_position_ned(v, boot_ms)
        if mid == M.MAVLINK_MSG_ID_ATTITUDE:
            return tm.attitude(v, boot_ms)
        if mid == M.MAVLINK_MSG_ID_GPS_RAW_INT:
            return tm.gps_raw_int(v, self.origin, usec)
        if mid == M.MAVLINK_MSG_ID_HOME_POSITION:
            return tm.home_position(v, self.origin, usec)
        if mid == M.MAVLINK_MSG_ID_VFR_HUD:
            return tm.vfr_hud(v, self.origin)
        if mid == M.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN:
            return tm.gps_global_origin(self.origin, usec)
        if mid == M.MAVLINK_MSG_ID_AUTOPILOT_VERSION:
            return tm.autopilot_version(v)
        return self._build_extra(mid, v, boot_ms, usec)

    def _build_extra(self, mid: int, v: SimVehicle, boot_ms: int, usec: int):
        """The further PX4 onboard streams (`--rates px4`, or switched on by a client)."""
        o = self.origin
        if mid == M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION:
            return tx.attitude_quaternion(v, boot_ms)
        if mid == M.MAVLINK_MSG_ID_HIGHRES_IMU:
            return tx.highres_imu(v, usec, o)
        if mid == M.MAVLINK_MSG_ID_ODOMETRY:
            return tx.odometry(v, usec)
        if mid == M.MAVLINK_MSG_ID_ALTITUDE:
            return tx.altitude(v, usec, o)
        if mid == M.MAVLINK_MSG_ID_ATTITUDE_TARGET:
            return tx.attitude_target(v, boot_ms)
        if mid == M.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT:
            return tx.nav_controller_output(v)
        if mid == M.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT:
            return tx.position_target_global_int(v, o, boot_ms)
        if mid == M.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED:
            return tx.position_target_local_ned(v, boot_ms)
        if mid == M.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW:
            return tx.servo_output_raw(v, usec)
        if mid == M.MAVLINK_MSG_ID_ESTIMATOR_STATUS:
            return tx.estimator_status(usec)
        if mid == M.MAVLINK_MSG_ID_SYSTEM_TIME:
            return tx.system_time(boot_ms, int(time.time() * 1e6))
        if mid == M.MAVLINK_MSG_ID_UTM_GLOBAL_POSITION:
            return tx.utm_global_position(v, o, int(time.time() * 1e6))
        if mid == M.MAVLINK_MSG_ID_VIBRATION:
            return tx.vibration(usec)
        if mid == M.MAVLINK_MSG_ID_WIND_COV:
            return tx.wind_cov(v, usec, o)
        return None

    def position_due(self, now: float) -> bool:
        """Will this step's tick send a message with the geodetic position?"""
        for st in self.streams.values():
            nd = st.next_due
            if nd.get(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, math.inf) <= now or nd.get(M.MAVLINK_MSG_ID_GPS_RAW_INT, math.inf) <= now:
                return True
        return False

    def send_now(self, mid: int, link: Link, addr: Addr) -> bool:
        """REQUEST_MESSAGE: one message now, to the requester's link."""
        msg = self._build(mid)
        if msg is None:
            return False
        link.send(msg, reply_to=addr)
        return True

    def tick(self, now: float) -> None:
        """After a physics step: faults, status texts, events, due streams."""
        v = self.vehicle
        if self.cut_until is not None and now >= self.cut_until:
            self.cut_until = None
            v.params.put("SIM_CUT_FOR", 0.0)
            v.set_param("SIM_LINK_CUT", 0)
            self._event({"event": "link_restored", "vehicle": v.id, "why": "SIM_CUT_FOR elapsed"})
            self._apply_faults()
        self._flush_texts()
        while v.events:
            self._event(v.events.pop(0))
        self._cache.clear()
        if v.home_changed:  # PX4 publishes a new home at once (it resets at every arming)
            v.home_changed = False
            self.broadcast(tm.home_position(v, self.origin, int(now * 1e6)))
        for name, link in self.links.items():
            for mid in self.streams[name].due(now):
                msg = self._cache.get(mid)
                if msg is None:
                    msg = self._cache[mid] = self._build(mid)
                if msg is not None:
                    link.send(msg)
            link.flush()

    def _event(self, e: dict) -> None:
        self.on_event(e)

    def _apply_faults(self) -> None:
        p = self.vehicle.params
        mask = int(p["SIM_LINK_MASK"])
        cut = p["SIM_LINK_CUT"] >= 1
        loss = p["SIM_PKT_LOSS"] / 100.0
        delay = p["SIM_LATENCY_MS"] / 1000.0 / self.speedup
        for name, link in self.links.items():
            if mask & LINK_BITS[name]:
                f = link.fault
                if f.cut != cut or f.loss != loss or f.delay != delay:
                    link.fault = LinkFault(cut, loss, delay)
            elif link.fault.cut or link.fault.loss or link.fault.delay:
                link.fault = LinkFault()

    # ------------------------------------------------------------------ input

    def handle(self, msg, link: Link, addr: Addr, control_only: bool) -> None:
        t = msg.get_type()
        fn = _HANDLERS.get(t)
        if fn is not None:
            fn(self, msg, link, addr, control_only)

    def _for_me(self, target_system: int, target_component: int | None = None) -> bool:
        if target_system not in (0, self.vehicle.sysid):
            return False
        return target_component is None or target_component in (0, 1)

    def _command(self, msg, link, addr, _control) -> None:
        if not self._for_me(msg.target_system, msg.target_component):
            return
        c = commands.from_int(msg) if msg.get_type() == "COMMAND_INT" else commands.from_long(msg)
        # Fault injection (SIM_CMD_FAULT): refuse, or never answer, every flight command.
        fault = int(self.vehicle.params[SIM_CMD_FAULT]) if c.command in FLIGHT_COMMANDS else CMD_FAULT_NONE
        if fault == CMD_FAULT_SILENT:
            return
        result = mavlink.MAV_RESULT_DENIED if fault == CMD_FAULT_DENY else commands.execute(self, c, link, addr)
        link.send(tm.command_ack(c.command, result, msg.get_srcSystem(), msg.get_srcComponent()), reply_to=addr)
        self._flush_texts()

    def _flush_texts(self) -> None:
        v = self.vehicle
        while v.texts:
            sev, text = v.texts.pop(0)
            if len(text) > tm.STATUSTEXT_CHUNK:
                self._text_id = self._text_id % 0xFFFF + 1
            for chunk in tm.statustext(sev, text, self._text_id):
                self.broadcast(chunk)

    # parameters ------------------------------------------------------------

    def _param_value(self, name: str, link: Link, addr: Addr, bypass: bool, to_all: bool = False) -> None:
        p = self.vehicle.params
        bytewise = self.vehicle.profile.int_params_bytewise and p.spec(name).integer and not name.startswith("SIM_")
        msg = tm.param_value(name, p[name], len(p), p.index_of(name), bytewise)
        if name.startswith("SIM_"):
            # The control channel: the requester always gets its answer, even through a
            # cut this very PARAM_SET just made (acw sitl-ctl waits for this echo).
            link.send(msg, reply_to=addr, bypass=True)
            if to_all and not bypass:
                for other in self.links.values():
                    other.send(msg)
        elif to_all:
            for other in self.links.values():
                other.send(msg, reply_to=addr if other is link else None)
        else:
            link.send(msg, reply_to=addr, bypass=bypass)

    def _param_read(self, msg, link, addr, control_only) -> None:
        if not self._for_me(msg.target_system, msg.target_component):
            return
        p = self.vehicle.params
        name = _text(msg.param_id)
        if msg.param_index >= 0 and not control_only:
            if msg.param_index >= len(p):
                return
            name = p.by_index(msg.param_index)[0]
        if name in p:
            self._param_value(name, link, addr, control_only)

    def _param_list(self, msg, link, addr, _control) -> None:
        if not self._for_me(msg.target_system, msg.target_component):
            return
        for name in self.vehicle.params.names():
            self._param_value(name, link, addr, False)

    def _param_set(self, msg, link, addr, control_only) -> None:
        if not self._for_me(msg.target_system, msg.target_component):
            return
        v = self.vehicle
        name = _text(msg.param_id)
        value = msg.param_value
        if msg.param_type in INT_TYPES:  # PX4 encodes integers bytewise in the float field
            value = float(struct.unpack("<i", struct.pack("<f", value))[0])
        if name not in v.params:
            self.say(M.MAV_SEVERITY_WARNING, f"[pm] unknown param: {name}")
            self._flush_texts()
            return
        was_cut = v.params["SIM_LINK_CUT"] >= 1
        try:
            v.set_param(name, value)
        except ParamError as e:
            self.say(M.MAV_SEVERITY_WARNING, str(e))
            # PX4 answers with the unchanged value, so the client sees it was refused.
            self._param_value(name, link, addr, control_only)
            self._flush_texts()
            return
        self._param_side_effects(name, was_cut)
        self._param_value(name, link, addr, control_only, to_all=True)

    def _param_side_effects(self, name: str, was_cut: bool) -> None:
        """Fault parameters; events only on a change (a resent PARAM_SET is a no-op)."""
        v, now = self.vehicle, self.now()
        if name == "SIM_CUT_FOR":
            secs = v.params["SIM_CUT_FOR"]
            if secs > 0:
                self.cut_until = now + secs
                v.params.put("SIM_LINK_CUT", 1)
                if not was_cut:
                    self._event({"event": "link_cut", "vehicle": v.id, "for_s": secs})
        elif name == "SIM_LINK_CUT":
            cut = v.params["SIM_LINK_CUT"] >= 1
            if not cut:
                self.cut_until = None
                v.params.put("SIM_CUT_FOR", 0.0)
            if cut != was_cut:
                self._event({"event": "link_cut" if cut else "link_restored", "vehicle": v.id})
        self._apply_faults()

    # offboard --------------------------------------------------------------

    def _local_setpoint(self, msg, link, addr, _control) -> None:
        if not self._for_me(msg.target_system, msg.target_component):
            return
        v = self.vehicle
        tmask = msg.type_mask
        frame = msg.coordinate_frame
        pos: list[float | None] = [None, None, None]
        vel: list[float | None] = [None, None, None]
        # NED → ENU; body frames rotate by the current yaw; offset frames add the position.
        n, e, d = msg.x, msg.y, msg.z
        vn, ve, vd = msg.vx, msg.vy, msg.vz
        if frame in (M.MAV_FRAME_BODY_NED, M.MAV_FRAME_BODY_OFFSET_NED, M.MAV_FRAME_BODY_FRD):
            c, s = math.cos(v.yaw), math.sin(v.yaw)
            n, e = n * c - e * s, n * s + e * c
            vn, ve = vn * c - ve * s, vn * s + ve * c
        elif frame not in (M.MAV_FRAME_LOCAL_NED, M.MAV_FRAME_LOCAL_OFFSET_NED):
            return
        offset = frame in (M.MAV_FRAME_LOCAL_OFFSET_NED, M.MAV_FRAME_BODY_OFFSET_NED, M.MAV_FRAME_BODY_NED, M.MAV_FRAME_BODY_FRD)
        enu = (e, n, -d)
        for i, bit in enumerate((2, 1, 4)):  # ENU axis i ← NED bit (x=1 north, y=2 east, z=4 down)
            if not tmask & bit and math.isfinite(enu[i]):
                pos[i] = enu[i] + (v.pos[i] if offset else 0.0)
        venu = (ve, vn, -vd)
        for i, bit in enumerate((16, 8, 32)):
            if not tmask & bit and math.isfinite(venu[i]):
                vel[i] = venu[i]
        v.offboard_setpoint(Setpoint((pos[0], pos[1], pos[2]), (vel[0], vel[1], vel[2]), self.now()))

    def _global_setpoint(self, msg, link, addr, _control) -> None:
        if not self._for_me(msg.target_system, msg.target_component):
            return
        v = self.vehicle
        tmask = msg.type_mask
        frame = msg.coordinate_frame
        if frame not in commands.AMSL_FRAMES | commands.RELATIVE_FRAMES:
            return
        pos: list[float | None] = [None, None, None]
        vel: list[float | None] = [None, None, None]
        alt = msg.alt
        if frame in commands.RELATIVE_FRAMES:
            alt = self.origin.to_geodetic(v.home)[2] + alt
        cur = self.origin.to_geodetic((v.pos[0], v.pos[1], v.pos[2]))
        e, n, u = self.origin.to_enu(msg.lat_int / 1e7, msg.lon_int / 1e7, alt if math.isfinite(alt) else cur[2])
        if not tmask & 1 and not tmask & 2:
            pos[0], pos[1] = e, n
        if not tmask & 4 and math.isfinite(alt):
            pos[2] = u
        for i, (bit, val) in enumerate(((16, msg.vy), (8, msg.vx), (32, -msg.vz))):
            if not tmask & bit and math.isfinite(val):
                vel[i] = val
        v.offboard_setpoint(Setpoint((pos[0], pos[1], pos[2]), (vel[0], vel[1], vel[2]), self.now()))

    # misc ------------------------------------------------------------------

    def _mission_list(self, msg, link, addr, _control) -> None:
        if not self._for_me(msg.target_system, msg.target_component):
            return
        link.send(M.MAVLink_mission_count_message(msg.get_srcSystem(), msg.get_srcComponent(), 0,
                                                  getattr(msg, "mission_type", 0)), reply_to=addr)

    def _timesync(self, msg, link, addr, _control) -> None:
        if msg.tc1 == 0:
            link.send(M.MAVLink_timesync_message(int(self.now() * 1e9), msg.ts1), reply_to=addr)


FTP_NAK, FTP_ERR_UNKNOWN_COMMAND = 129, 7


def _ftp(self: Autopilot, msg, link, addr, _control) -> None:
    """MAVLink FTP is not simulated: NAK every request at once, so MAVProxy and QGroundControl
    fall back to the parameter protocol instead of waiting for a time-out."""
    if msg.target_system not in (0, self.vehicle.sysid) or msg.target_component not in (0, 1):
        return
    req = bytes(msg.payload)
    if len(req) < 12:
        return
    seq = int.from_bytes(req[0:2], "little")
    reply = bytearray(251)
    reply[0:2] = ((seq + 1) & 0xFFFF).to_bytes(2, "little")
    reply[2] = req[2]  # session
    reply[3] = FTP_NAK
    reply[4] = 1  # size: one error byte
    reply[5] = req[3]  # the request's opcode
    reply[12] = FTP_ERR_UNKNOWN_COMMAND
    link.send(M.MAVLink_file_transfer_protocol_message(0, msg.get_srcSystem(), msg.get_srcComponent(), list(reply)),
              reply_to=addr)


_HANDLERS = {
    "FILE_TRANSFER_PROTOCOL": _ftp,
    "COMMAND_LONG": Autopilot._command,
    "COMMAND_INT": Autopilot._command,
    "PARAM_REQUEST_READ": Autopilot._param_read,
    "PARAM_REQUEST_LIST": Autopilot._param_list,
    "PARAM_SET": Autopilot._param_set,
    "SET_POSITION_TARGET_LOCAL_NED": Autopilot._local_setpoint,
    "SET_POSITION_TARGET_GLOBAL_INT": Autopilot._global_setpoint,
    "MISSION_REQUEST_LIST": Autopilot._mission_list,
    "TIMESYNC": Autopilot._timesync,
}
