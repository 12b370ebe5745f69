"""Helpers for the stub's tests (imported as `stubkit`; fixtures are in conftest.py): an in-process stub, a pymavlink GCS socket, MAVSDK clients.

Every socket uses the `port_offset` fixture's shifted ports (never PX4's real ones), so
these tests can run next to other test suites on one machine.
"""

from __future__ import annotations

import asyncio
import contextlib
import time
from collections.abc import AsyncIterator, Callable

from pymavlink.dialects.v20 import common as mavlink

from acw.config import Fleet, Vehicle
from acw.link.signing import Signer, Verdict, Verifier
from acw.world import World
from sitl_stub.server import Stub, StubConfig

M = mavlink


@contextlib.asynccontextmanager
async def running_stub(world: World, fleet: Fleet, **kw) -> AsyncIterator[Stub]:
    kw.setdefault("speedup", 20.0)
    async with Stub(StubConfig(world, fleet, **kw)) as stub:
        yield stub


class GcsSocket(asyncio.DatagramProtocol):
    """A minimal pymavlink GCS on the fleet's GCS port (signed when given a key)."""

    def __init__(self, key: bytes | None, sysid: int = 255, compid: int = 190, link_id: int = 7) -> None:
        self.tx = M.MAVLink(None, sysid, compid)
        self.rx = M.MAVLink(None, sysid, compid)
        self.rx.robust_parsing = True
        self.verifier = Verifier(key) if key else None
        if key:
            Signer(key).setup(self.tx, link_id)  # stamped once; pymavlink counts up from there
        self.rejected = 0  # frames that failed our signature check
        self.queue: asyncio.Queue = asyncio.Queue()
        self.transport = None

    @classmethod
    async def open(cls, port: int, key: bytes | None, **kw) -> GcsSocket:
        loop = asyncio.get_running_loop()
        _, proto = await loop.create_datagram_endpoint(lambda: cls(key, **kw), local_addr=("127.0.0.1", port))
        return proto

    def connection_made(self, transport) -> None:
        self.transport = transport

    def datagram_received(self, data: bytes, addr) -> None:
        p = self.rx
        p.buf, p.buf_index, p.expected_length = bytearray(), 0, M.HEADER_LEN_V1 + 2
        for m in p.parse_buffer(data) or []:
            if m.get_type() in ("BAD_DATA", "UNKNOWN"):
                continue
            if self.verifier is not None and self.verifier.check_msg(m) is not Verdict.OK:
                self.rejected += 1
                continue
            self.queue.put_nowait(m)

    def error_received(self, exc) -> None:
        pass

    def close(self) -> None:
        if self.transport:
            self.transport.close()

    def send(self, msg, vehicle: Vehicle) -> bytes:
        data = msg.pack(self.tx)
        self.tx.seq = (self.tx.seq + 1) & 0xFF
        self.transport.sendto(data, ("127.0.0.1", vehicle.stub_gcs_port))
        return data

    def send_raw(self, data: bytes, port: int) -> None:
        self.transport.sendto(data, ("127.0.0.1", port))

    def drain(self) -> list:
        out = []
        while not self.queue.empty():
            out.append(self.queue.get_nowait())
        return out

    async def wait_for(self, pred: Callable[[object], bool], timeout: float = 5.0):
        """The next received message matching pred (messages before it are consumed)."""
        async def get():
            while True:
                m = await self.queue.get()
                if pred(m):
                    return m
        return await asyncio.wait_for(get(), timeout)

    async def command(self, vehicle: Vehicle, cmd: int, *params: float, timeout: float = 3.0) -> int:
        p = list(params) + [0.0] * (7 - len(params))
        self.drain()
        self.send(self.tx.command_long_encode(vehicle.sysid, 1, cmd, 0, *p), vehicle)
        ack = await self.wait_for(lambda m: m.get_type() == "COMMAND_ACK" and m.get_srcSystem() == vehicle.sysid
                                  and m.command == cmd, timeout)
        return ack.result



async def until(pred: Callable[[], bool], timeout: float = 10.0, every: float = 0.01) -> None:
    """Poll a cheap condition (wall seconds)."""
    deadline = time.monotonic() + timeout
    while not pred():
        if time.monotonic() > deadline:
            raise TimeoutError("condition not met")
        await asyncio.sleep(every)


class Drone:
    """A MAVSDK 4.x client of one vehicle's API link (what a companion would hold)."""

    def __init__(self, mavsdk, system) -> None:
        from mavsdk.asyncio.plugins.action import ActionAsync
        from mavsdk.asyncio.plugins.offboard import OffboardAsync
        from mavsdk.asyncio.plugins.param import ParamAsync
        from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

        self.mavsdk, self.system = mavsdk, system
        self.telemetry = TelemetryAsync(system)
        self.action = ActionAsync(system)
        self.offboard = OffboardAsync(system)
        self.param = ParamAsync(system)

    async def first(self, subscribe, pred: Callable[[object], bool] = bool, timeout: float = 10.0):
        """The first value of a telemetry subscription that satisfies pred."""
        gen = subscribe()

        async def scan():
            async for x in gen:
                if pred(x):
                    return x
        try:
            return await asyncio.wait_for(scan(), timeout)
        finally:
            await gen.aclose()


@contextlib.asynccontextmanager
async def mavsdk_drone(vehicle: Vehicle, timeout: float = 15.0) -> AsyncIterator[Drone]:
    """MAVSDK on udpin://0.0.0.0:<api_port>, as a companion connects (no gRPC in mavsdk 4.x)."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk

    cfg = Configuration.create_with_component_type(ComponentType.COMPANION_COMPUTER)
    async with Mavsdk(cfg) as m:
        await m.add_any_connection(f"udpin://0.0.0.0:{vehicle.api_port}")
        system = await m.first_autopilot(timeout_s=timeout)
        assert system is not None, f"MAVSDK saw no autopilot on {vehicle.api_port}"
        drone = Drone(m, system)
        try:
            yield drone
        finally:  # plugins first, also after a failure: Mavsdk's own destroy hangs otherwise
            for plugin in (drone.telemetry, drone.action, drone.offboard, drone.param):
                destroy = getattr(plugin, "destroy", None)
                if destroy:
                    destroy()
