"""Run-time control of a running stub over MAVLink: the battery faker and fault injection.

`acw sitl-ctl` and the campaign runner use this: a PARAM_SET on the vehicle's signed GCS
link (port 18570+i), waiting for the PARAM_VALUE echo, resending until it comes. It works
while the vehicle's links are cut, because the stub keeps obeying SIM_* parameters then.

    await set_param(fleet.by_id("uav_1"), "SIM_BAT_LEVEL", 0.2, key=load_key())
"""

from __future__ import annotations

import asyncio
import math
import random

from pymavlink.dialects.v20 import common as mavlink

from acw.config import Vehicle
from acw.link.signing import Signer, Verdict, Verifier
from sitl_stub.params import ParamError, Params

CTL_SYSID, CTL_COMPID = 255, mavlink.MAV_COMP_ID_USER1


class ControlError(RuntimeError):
    """The stub did not answer, or refused the value."""


class _Proto(asyncio.DatagramProtocol):
    def __init__(self, on_data) -> None:
        self.on_data = on_data

    def datagram_received(self, data: bytes, addr) -> None:  # type: ignore[override]
        self.on_data(data)

    def error_received(self, exc: Exception) -> None:
        pass


class ParamClient:
    """One UDP socket that talks to the GCS links of a stub's vehicles (signed when keyed)."""

    def __init__(self, key: bytes | None, host: str = "127.0.0.1") -> None:
        self.key = key
        self.host = host
        self.tx = mavlink.MAVLink(None, CTL_SYSID, CTL_COMPID)
        self.rx = mavlink.MAVLink(None, CTL_SYSID, CTL_COMPID)
        self.rx.robust_parsing = True
        # Our own signing stream (random link id): never collides with the GCS's stream.
        self.signer = Signer(key) if key else None
        if self.signer:
            self.signer.setup(self.tx, random.randint(1, 255))
        self.verifier = Verifier(key) if key else None
        self._transport: asyncio.DatagramTransport | None = None
        # Answers are matched to requests by (sysid, parameter name).
        self._waiters: dict[tuple[int, str], list[asyncio.Future]] = {}

    async def __aenter__(self) -> "ParamClient":
        loop = asyncio.get_running_loop()
        self._transport, _ = await loop.create_datagram_endpoint(lambda: _Proto(self._on_data), local_addr=("0.0.0.0", 0))
        return self

    async def __aexit__(self, *exc) -> None:
        if self._transport:
            self._transport.close()

    def _send(self, msg, port: int) -> None:
        assert self._transport is not None
        if self.signer:
            self.signer.stamp(self.tx)
        data = msg.pack(self.tx)
        self.tx.seq = (self.tx.seq + 1) & 0xFF
        self._transport.sendto(data, (self.host, port))

    def _frames(self, data: bytes) -> list:
        p = self.rx
        p.buf, p.buf_index, p.expected_length = bytearray(), 0, mavlink.HEADER_LEN_V1 + 2
        out = []
        for m in p.parse_buffer(data) or []:
            if m.get_type() in ("BAD_DATA", "UNKNOWN"):
                continue
            if self.verifier is not None and self.verifier.check_msg(m) is not Verdict.OK:
                continue
            out.append(m)
        return out

    def _on_data(self, data: bytes) -> None:
        for m in self._frames(data):
            if m.get_type() != "PARAM_VALUE":
                continue
            pid = m.param_id.decode() if isinstance(m.param_id, bytes) else m.param_id
            for fut in self._waiters.pop((m.get_srcSystem(), pid), []):
                if not fut.done():
                    fut.set_result(float(m.param_value))

    async def _exchange(self, v: Vehicle, name: str, request, timeout: float, retry: float) -> float:
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        while (left := deadline - loop.time()) > 0:
            fut = loop.create_future()
            self._waiters.setdefault((v.sysid, name), []).append(fut)
            self._send(request, v.stub_gcs_port)
            try:
                return await asyncio.wait_for(fut, min(retry, left))
            except asyncio.TimeoutError:
                continue
        raise ControlError(
            f"{v.id}: no PARAM_VALUE for {name} from {self.host}:{v.stub_gcs_port} within {timeout:g} s "
            "(is the stub running, with the same --port-offset and signing key?)"
        )

    async def get(self, v: Vehicle, name: str, *, timeout: float = 3.0, retry: float = 0.3) -> float:
        _check_name(name)
        req = self.tx.param_request_read_encode(v.sysid, 1, name.encode(), -1)
        return await self._exchange(v, name, req, timeout, retry)

    async def set(self, v: Vehicle, name: str, value: float, *, timeout: float = 3.0, retry: float = 0.3) -> float:
        want = _check_value(name, value)
        req = self.tx.param_set_encode(v.sysid, 1, name.encode(), want, mavlink.MAV_PARAM_TYPE_REAL32)
        got = await self._exchange(v, name, req, timeout, retry)
        if got != want and not (math.isnan(got) and math.isnan(want)):
            raise ControlError(f"{v.id}: {name} refused {value:g}, it stays {got:g}")
        return got


_TABLE = Params()


def _check_name(name: str) -> None:
    if name not in _TABLE:
        raise ControlError(f"unknown parameter {name!r}; the stub has: {', '.join(_TABLE.names())}")


def _check_value(name: str, value: float) -> float:
    _check_name(name)
    try:
        return Params().set(name, value)
    except ParamError as e:
        raise ControlError(str(e)) from None


async def set_param(v: Vehicle, name: str, value: float, *, key: bytes | None, host: str = "127.0.0.1",
                    timeout: float = 3.0) -> float:
    """Set one parameter of one running vehicle; returns the value the stub echoed."""
    async with ParamClient(key, host) as c:
        return await c.set(v, name, value, timeout=timeout)


async def get_param(v: Vehicle, name: str, *, key: bytes | None, host: str = "127.0.0.1",
                    timeout: float = 3.0) -> float:
    async with ParamClient(key, host) as c:
        return await c.get(v, name, timeout=timeout)


async def set_params(vehicles: list[Vehicle], values: dict[str, float], *, key: bytes | None,
                     host: str = "127.0.0.1", timeout: float = 3.0) -> dict[str, dict[str, float]]:
    """Several parameters on several vehicles, concurrently per vehicle."""
    async with ParamClient(key, host) as c:
        async def one(v: Vehicle) -> tuple[str, dict[str, float]]:
            return v.id, {n: await c.set(v, n, x, timeout=timeout) for n, x in values.items()}
        return dict(await asyncio.gather(*(one(v) for v in vehicles)))
