"""Run-time control of a running SITL stub over MAVLink: the battery faker and fault injection.

The one client of the stub's SIM_* parameters (acw.simparams), used by `acw sitl-ctl`, the
dashboard and the campaign runner: a PARAM_SET (or PARAM_REQUEST_READ) on the vehicle's
signed GCS link (port 18570+i), waiting for the PARAM_VALUE echo, resending until it
comes or the time-out passes. It works while the vehicle's links are cut, because the
stub keeps obeying SIM_* parameters then, and it never takes the GCS's partner lock.

    await set_param(fleet.by_id("uav_1"), "SIM_BAT_LEVEL", 0.2, key=load_key())

The client talks over a socket of its own (`async with ParamClient(key) as c`), or over a
socket someone else owns (`sender=`) whose listener hands it every PARAM_VALUE it sees
(`on_param_value`): the campaign runner sends from its telemetry socket that way.
"""

from __future__ import annotations

import asyncio
import math
import random
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from acw.config import Vehicle
from acw.link.signing import Signer, Verdict, Verifier
from acw.simparams import ParamError, ParamTable

CTL_SYSID, CTL_COMPID = 255, mavlink.MAV_COMP_ID_USER1
DEFAULT_TIMEOUT = 3.0  # wall seconds for one parameter
DEFAULT_RETRY = 0.3  # wall seconds between resends

Addr = tuple[str, int]
Sender = Callable[[bytes, Addr], None]

_TABLE = ParamTable()


class ControlError(RuntimeError):
    """The stub did not answer, or refused the value."""


class _Proto(asyncio.DatagramProtocol):
    def __init__(self, on_data: Callable[[bytes], None]) -> None:
        self.on_data = on_data

    def datagram_received(self, data: bytes, addr: Addr) -> None:
        self.on_data(data)

    def error_received(self, exc: Exception) -> None:
        pass


class ParamClient:
    """Talks to the GCS links of a stub's vehicles (signed when keyed)."""

    def __init__(self, key: bytes | None, host: str = "127.0.0.1", *, compid: int = CTL_COMPID,
                 link_id: int | None = None, sender: Sender | None = None) -> None:
        """`sender` sends over a socket owned elsewhere (answers then come through
        `on_param_value`); without it the client opens its own as a context manager.
        `link_id` is the signing stream's link id (random by default: never the GCS's)."""
        self.key = key
        self.host = host
        self.tx = mavlink.MAVLink(None, CTL_SYSID, compid)
        self.rx = mavlink.MAVLink(None, CTL_SYSID, compid)
        self.rx.robust_parsing = True
        self.signer = Signer(key) if key else None
        if self.signer:
            self.signer.setup(self.tx, random.randint(1, 255) if link_id is None else link_id)
        self.verifier = Verifier(key) if key else None
        self._sender = sender
        self._transport: asyncio.DatagramTransport | None = None
        # Answers are matched to requests by (sysid, parameter name).
        self._waiters: dict[tuple[int, str], list[asyncio.Future[float]]] = {}

    async def __aenter__(self) -> ParamClient:
        if self._sender is None:
            loop = asyncio.get_running_loop()
            self._transport, _ = await loop.create_datagram_endpoint(lambda: _Proto(self.feed),
                                                                     local_addr=("0.0.0.0", 0))
        return self

    async def __aexit__(self, *exc: object) -> None:
        if self._transport:
            self._transport.close()
            self._transport = None

    # ------------------------------------------------------------------ wire

    def _send(self, msg: Any, port: int) -> None:
        if self.signer:
            self.signer.stamp(self.tx)
        data = msg.pack(self.tx)
        self.tx.seq = (self.tx.seq + 1) & 0xFF
        dest = (self.host, port)
        if self._sender is not None:
            self._sender(data, dest)
        elif self._transport is not None:
            self._transport.sendto(data, dest)
        else:
            raise ControlError("the parameter client is not open (use `async with ParamClient(...)`)")

    def _frames(self, data: bytes) -> list[Any]:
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

    def feed(self, data: bytes) -> None:
        """One datagram from the stub (the client's own socket)."""
        for m in self._frames(data):
            if m.get_type() != "PARAM_VALUE":
                continue
            pid = m.param_id.decode() if isinstance(m.param_id, bytes) else m.param_id
            self.on_param_value(m.get_srcSystem(), pid, float(m.param_value))

    def on_param_value(self, sysid: int, name: str, value: float) -> None:
        """A PARAM_VALUE from vehicle `sysid`: answers the requests waiting for it."""
        for fut in self._waiters.pop((sysid, name), []):
            if not fut.done():
                fut.set_result(value)

    async def _exchange(self, v: Vehicle, name: str, request: Any, timeout: float, retry: float,
                        want: float | None = None, asked: float | None = None) -> float:
        """Send `request` every `retry` s until a PARAM_VALUE for `name` comes (equal to `want`
        if given: a stray echo of an older value, e.g. another client's read, is not the answer)."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + timeout
        key = (v.sysid, name)
        other: float | None = None  # the last echo that was not `want`
        while (left := deadline - loop.time()) > 0:
            fut: asyncio.Future[float] = loop.create_future()
            self._waiters.setdefault(key, []).append(fut)
            self._send(request, v.stub_gcs_port)
            try:
                got = await asyncio.wait_for(fut, min(retry, left))
            except TimeoutError:
                continue
            finally:
                waiting = self._waiters.get(key)
                if waiting and fut in waiting:
                    waiting.remove(fut)
                    if not waiting:
                        del self._waiters[key]
            if want is None or _same(got, want):
                return got
            other = got
        if other is not None and want is not None:
            raise ControlError(f"{v.id}: {name} refused {want if asked is None else asked:g}, it stays {other:g}")
        raise ControlError(
            f"{v.id}: no PARAM_VALUE for {name} from {self.host}:{v.stub_gcs_port} within {timeout:g} s "
            "(is the stub running, with the same --port-offset and signing key?)"
        )

    # ------------------------------------------------------------------ requests

    async def get(self, v: Vehicle, name: str, *, timeout: float = DEFAULT_TIMEOUT,
                  retry: float = DEFAULT_RETRY) -> float:
        check_name(name)
        req = self.tx.param_request_read_encode(v.sysid, 1, name.encode(), -1)
        return await self._exchange(v, name, req, timeout, retry)

    async def set(self, v: Vehicle, name: str, value: float, *, timeout: float = DEFAULT_TIMEOUT,
                  retry: float = DEFAULT_RETRY) -> float:
        want = check_value(name, value)
        req = self.tx.param_set_encode(v.sysid, 1, name.encode(), want, mavlink.MAV_PARAM_TYPE_REAL32)
        return await self._exchange(v, name, req, timeout, retry, want, value)


def _same(a: float, b: float) -> bool:
    return a == b or (math.isnan(a) and math.isnan(b))


def check_name(name: str) -> None:
    """ControlError unless the stub has a parameter `name`."""
    if name not in _TABLE:
        raise ControlError(f"unknown parameter {name!r}; the stub has: {', '.join(_TABLE.names())}")


def check_value(name: str, value: float) -> float:
    """The REAL32 the stub will store for `value`, or ControlError if it would refuse it."""
    check_name(name)
    try:
        return _TABLE.encode(name, value)
    except ParamError as e:
        raise ControlError(str(e)) from None


async def set_param(v: Vehicle, name: str, value: float, *, key: bytes | None, host: str = "127.0.0.1",
                    timeout: float = DEFAULT_TIMEOUT) -> float:
    """Set one parameter of one running vehicle; returns the value the stub echoed."""
    async with ParamClient(key, host) as c:
        return await c.set(v, name, value, timeout=timeout)


async def get_param(v: Vehicle, name: str, *, key: bytes | None, host: str = "127.0.0.1",
                    timeout: float = DEFAULT_TIMEOUT) -> float:
    async with ParamClient(key, host) as c:
        return await c.get(v, name, timeout=timeout)


async def set_params(vehicles: list[Vehicle], values: dict[str, float], *, key: bytes | None,
                     host: str = "127.0.0.1", timeout: float = DEFAULT_TIMEOUT) -> dict[str, dict[str, float]]:
    """Several parameters on several vehicles, concurrently per vehicle."""
    async with ParamClient(key, host) as c:
        async def one(v: Vehicle) -> tuple[str, dict[str, float]]:
            return v.id, {n: await c.set(v, n, x, timeout=timeout) for n, x in values.items()}
        return dict(await asyncio.gather(*(one(v) for v in vehicles)))
