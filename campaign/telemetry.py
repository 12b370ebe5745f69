"""Vehicle telemetry for the runner: a passive MAVLink listener on an extra stub output.

Why not the GCS's view: the GCS is killed on purpose in some campaigns, and the invariants
(battery never empty, separation) must hold while it is down. The stub is started with
`--out 127.0.0.1:<this port>` (its documented extra GCS output), so this listener sees the
same autopilot streams a QGroundControl would, without sending anything back.
"""

from __future__ import annotations

import asyncio
import time
from collections.abc import Callable
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mavlink2

from acw.geometry import GeoOrigin, Vec3

LANDED_ON_GROUND = 1
LANDED_IN_AIR = 2
LANDED_TAKEOFF = 3
LANDED_LANDING = 4


@dataclass
class VehicleState:
    vid: str
    position: Vec3 | None = None
    battery: float | None = None  # 0..1
    landed_state: int = 0
    armed: bool = False
    system_status: int = 0
    custom_mode: int = 0
    last_seen: float = 0.0  # sim time
    dead: bool = False

    @property
    def on_ground(self) -> bool:
        if self.landed_state:
            return self.landed_state == LANDED_ON_GROUND
        return not self.armed


@dataclass
class Sample:
    t: float
    vid: str
    x: float
    y: float
    z: float
    battery: float | None
    landed_state: int
    armed: bool


@dataclass
class Telemetry:
    """Latest state per vehicle plus a thinned history for the report's plots."""

    origin: GeoOrigin
    sysids: dict[int, str]  # autopilot sysid -> vehicle id
    now: Callable[[], float]
    sample_period: float = 0.5  # sim seconds between recorded samples per vehicle
    states: dict[str, VehicleState] = field(default_factory=dict)
    samples: list[Sample] = field(default_factory=list)
    texts: list[tuple[float, str, str]] = field(default_factory=list)  # STATUSTEXT (t, vid, text)
    frames: int = 0
    _last_sample: dict[str, float] = field(default_factory=dict)
    _parsers: dict[tuple[str, int], mavlink2.MAVLink] = field(default_factory=dict)  # one per sender
    transport: asyncio.DatagramTransport | None = None
    port: int = 0
    on_param: Callable[[int, str, float], None] | None = None

    def __post_init__(self) -> None:
        for vid in self.sysids.values():
            self.states[vid] = VehicleState(vid)

    async def start(self, port: int = 0) -> int:
        loop = asyncio.get_running_loop()
        tel = self

        class Proto(asyncio.DatagramProtocol):
            def datagram_received(self, data: bytes, addr: tuple[str, int]) -> None:
                tel.feed(data, addr)

            def error_received(self, exc: Exception) -> None:
                pass

        self.transport, _ = await loop.create_datagram_endpoint(Proto, local_addr=("127.0.0.1", port))
        self.port = self.transport.get_extra_info("sockname")[1]
        return self.port

    def close(self) -> None:
        if self.transport is not None:
            self.transport.close()

    def feed(self, data: bytes, addr: tuple[str, int] = ("", 0)) -> None:
        parser = self._parsers.get(addr)
        if parser is None:
            parser = mavlink2.MAVLink(None)
            parser.robust_parsing = True
            self._parsers[addr] = parser
        try:
            msgs = parser.parse_buffer(data) or []
        except Exception:  # a garbled datagram is not the runner's business
            return
        for msg in msgs:
            self.handle(msg)

    def handle(self, msg: object) -> None:
        src = msg.get_srcSystem()  # type: ignore[attr-defined]
        if msg.get_srcComponent() != 1:  # type: ignore[attr-defined]
            return
        vid = self.sysids.get(src)
        if vid is None:
            return
        self.frames += 1
        st = self.states[vid]
        t = self.now()
        st.last_seen = t
        kind = msg.get_type()  # type: ignore[attr-defined]
        if kind == "GLOBAL_POSITION_INT":
            st.position = self.origin.to_enu(msg.lat / 1e7, msg.lon / 1e7, msg.alt / 1000.0)  # type: ignore[attr-defined]
            self._sample(t, st)
        elif kind == "BATTERY_STATUS":
            if msg.battery_remaining >= 0:  # type: ignore[attr-defined]
                st.battery = msg.battery_remaining / 100.0  # type: ignore[attr-defined]
        elif kind == "SYS_STATUS":
            if st.battery is None and msg.battery_remaining >= 0:  # type: ignore[attr-defined]
                st.battery = msg.battery_remaining / 100.0  # type: ignore[attr-defined]
        elif kind == "EXTENDED_SYS_STATE":
            st.landed_state = msg.landed_state  # type: ignore[attr-defined]
        elif kind == "HEARTBEAT":
            st.armed = bool(msg.base_mode & 128)  # type: ignore[attr-defined]
            st.system_status = msg.system_status  # type: ignore[attr-defined]
            st.custom_mode = msg.custom_mode  # type: ignore[attr-defined]
            # MAV_STATE_EMERGENCY / POWEROFF with an empty battery: the vehicle is dead.
            if msg.system_status in (6, 7) and (st.battery is not None and st.battery <= 0.0):  # type: ignore[attr-defined]
                st.dead = True
        elif kind == "PARAM_VALUE":
            pid = msg.param_id  # type: ignore[attr-defined]
            pid = pid.decode(errors="replace") if isinstance(pid, bytes) else str(pid)
            if self.on_param is not None:
                self.on_param(src, pid.rstrip("\x00"), float(msg.param_value))  # type: ignore[attr-defined]
        elif kind == "STATUSTEXT":
            text = msg.text if isinstance(msg.text, str) else msg.text.decode(errors="replace")  # type: ignore[attr-defined]
            self.texts.append((t, vid, text.rstrip("\x00")))
        if st.battery is not None and st.battery <= 0.0:
            st.dead = True

    def _sample(self, t: float, st: VehicleState) -> None:
        if st.position is None:
            return
        if t - self._last_sample.get(st.vid, -1e9) < self.sample_period:
            return
        self._last_sample[st.vid] = t
        x, y, z = st.position
        self.samples.append(Sample(round(t, 2), st.vid, round(x, 3), round(y, 3), round(z, 3),
                                   st.battery, st.landed_state, st.armed))

    def all_reporting(self, since: float = 0.0) -> bool:
        return all(s.position is not None and s.last_seen >= since for s in self.states.values())


def wall() -> float:
    return time.time()
