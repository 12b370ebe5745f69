"""Fixtures for the link tests: endpoints on ephemeral loopback ports and a lossy UDP relay.

Every socket binds port 0 (the kernel picks a free one), so these tests never collide with
other test runs on the machine; the lossy relay is a real socket in the middle, so lost
frames are really lost, not skipped in code.
"""

from __future__ import annotations

import asyncio
import random
from typing import Any, AsyncIterator, Callable

import pytest

from acw.link import COMPANION_COMPID, GCS_COMPID, GCS_SYSID, Endpoint, LinkTimings
from acw.link.keys import KEY_BYTES
from acw.simclock import SimClock

# 10x: a 5 s loss time-out is 0.5 s of wall time, long enough on a loaded 2-core machine.
SPEEDUP = 10.0
LOCAL = ("127.0.0.1", 0)
GCS = (GCS_SYSID, GCS_COMPID)


@pytest.fixture
def key() -> bytes:
    return bytes(random.Random(4).randrange(256) for _ in range(KEY_BYTES))


@pytest.fixture
def clock() -> SimClock:
    return SimClock(SPEEDUP)


class LossyRelay:
    """A UDP relay between clients and one server that drops datagrams at random.

    Each client address gets its own upstream socket, so the server sees one address per
    client (as without the relay). `loss_up` applies client → server, `loss_down` back.
    """

    def __init__(self, server: tuple[str, int], loss_up: float, loss_down: float, seed: int = 1) -> None:
        self.server = server
        self.loss_up, self.loss_down = loss_up, loss_down
        self.rng = random.Random(seed)
        self.dropped = 0
        self.passed = 0
        self._down: asyncio.DatagramTransport | None = None
        self._up: dict[tuple[str, int], asyncio.DatagramTransport] = {}
        self._opening: dict[tuple[str, int], list[bytes]] = {}  # datagrams waiting for their upstream socket

    async def start(self) -> tuple[str, int]:
        loop = asyncio.get_running_loop()
        self._down, _ = await loop.create_datagram_endpoint(lambda: _Cb(self._from_client), local_addr=LOCAL)
        return self._down.get_extra_info("sockname")[:2]

    def _drop(self, p: float) -> bool:
        if self.rng.random() < p:
            self.dropped += 1
            return True
        self.passed += 1
        return False

    def _from_client(self, data: bytes, addr: Any) -> None:
        if self._drop(self.loss_up):
            return
        up = self._up.get(addr)
        if up is not None:
            up.sendto(data)
        elif addr in self._opening:
            self._opening[addr].append(data)
        else:
            self._opening[addr] = [data]
            asyncio.ensure_future(self._open_up(addr))

    async def _open_up(self, addr: Any) -> None:
        loop = asyncio.get_running_loop()
        up, _ = await loop.create_datagram_endpoint(
            lambda: _Cb(lambda d, _a: self._from_server(d, addr)), local_addr=LOCAL, remote_addr=self.server)
        self._up[addr] = up
        for data in self._opening.pop(addr):
            up.sendto(data)

    def _from_server(self, data: bytes, client: Any) -> None:
        if self._down and not self._drop(self.loss_down):
            self._down.sendto(data, client)

    def close(self) -> None:
        if self._down:
            self._down.close()
        for t in self._up.values():
            t.close()


class _Cb(asyncio.DatagramProtocol):
    def __init__(self, fn: Callable[[bytes, Any], None]) -> None:
        self.fn = fn

    def datagram_received(self, data: bytes, addr: Any) -> None:
        self.fn(data, addr)


@pytest.fixture
async def make_endpoints(key: bytes, clock: SimClock) -> AsyncIterator[Callable[..., Any]]:
    """make_endpoints(loss_up=0, loss_down=0, agents=1, ...) → (gcs, [agent endpoints], relay|None).

    The GCS is a server; each agent a client (sysid 1, 2, ...; compid 191) talking to it
    through a lossy relay when any loss is asked for. All endpoints are closed at the end.
    """
    opened: list[Any] = []

    async def make(loss_up: float = 0.0, loss_down: float = 0.0, agents: int = 1, seed: int = 1,
                   timings: LinkTimings | None = None, gcs_key: bytes | None | str = "same",
                   agent_key: bytes | None | str = "same") -> tuple[Endpoint, list[Endpoint], LossyRelay | None]:
        gk = key if gcs_key == "same" else gcs_key
        ak = key if agent_key == "same" else agent_key
        gcs = await Endpoint.server(LOCAL, sysid=GCS_SYSID, compid=GCS_COMPID, signing_key=gk, clock=clock,
                                    timings=timings, name="gcs")
        opened.append(gcs)
        target = gcs.local_address
        relay = None
        if loss_up or loss_down:
            relay = LossyRelay(target, loss_up, loss_down, seed)
            opened.append(relay)
            target = await relay.start()
        eps = []
        for i in range(agents):
            ep = await Endpoint.client(target, bind=LOCAL, sysid=i + 1, compid=COMPANION_COMPID, signing_key=ak,
                                       clock=clock, timings=timings, name=f"agent{i + 1}")
            opened.append(ep)
            eps.append(ep)
        return gcs, eps, relay

    yield make
    for o in reversed(opened):
        if isinstance(o, LossyRelay):
            o.close()
        else:
            await o.close()


async def introduce(gcs: Endpoint, agent: Endpoint) -> None:
    """Make the GCS learn the agent's address (as the agent's first beacon would), retrying
    over a lossy link."""
    from acw.link import codec

    key = (agent.sysid, agent.compid)
    for _ in range(100):
        heard = gcs.expect("ACW_AGENT_BEACON", lambda m: (m.get_srcSystem(), m.get_srcComponent()) == key)
        agent.send(codec.make("ACW_AGENT_BEACON", agent_id=f"uav_{agent.sysid}"))
        try:
            await asyncio.wait_for(heard, 0.05)
            return
        except asyncio.TimeoutError:
            continue
    raise AssertionError("the GCS never heard the agent")


def beacons(gcs: Endpoint, agents: list[Endpoint]) -> None:
    """1 Hz beacons both ways, as the GCS and companions run them."""
    from acw.link import codec

    gcs.every(gcs.timings.beacon_period, lambda: gcs.broadcast(codec.make("ACW_PLANNER_BEACON", plan_version=1)))
    for a in agents:
        a.every(a.timings.beacon_period, lambda a=a: a.send(codec.make("ACW_AGENT_BEACON", agent_id=f"uav_{a.sysid}")))
