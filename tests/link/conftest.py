"""Fixtures for the link tests: endpoints on ephemeral loopback ports and a lossy UDP relay.

Every socket binds port 0 (the kernel picks a free one), so these tests never collide with
other test runs on the machine; the lossy relay is a real socket in the middle, so lost
frames are really lost, not skipped in code.
"""

from __future__ import annotations

import asyncio
import random
from collections.abc import AsyncIterator, Callable
from typing import Any

import pytest

from acw.link import COMPANION_COMPID, GCS_COMPID, GCS_SYSID, Endpoint, LinkTimings
from acw.link.keys import KEY_BYTES
from acw.link.lossy import LossyRelay
from acw.simclock import SimClock

# 5x: a 5 s loss time-out is 1 s of wall time, long enough on a loaded 2-core machine.
SPEEDUP = 5.0
LOCAL = ("127.0.0.1", 0)
GCS = (GCS_SYSID, GCS_COMPID)


def timings_for(loss: float) -> LinkTimings:
    """Default timings, except a 10 s loss time-out when half the frames are lost each way:
    there, 1 Hz beacons and 5 s would declare a live peer lost about once a minute
    (five beacons in a row lost), as docs/protocol.md says."""
    return LinkTimings(loss_timeout=10.0) if loss >= 0.5 else LinkTimings()


@pytest.fixture
def key() -> bytes:
    return bytes(random.Random(4).randrange(256) for _ in range(KEY_BYTES))


@pytest.fixture
def clock() -> SimClock:
    return SimClock(SPEEDUP)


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
        except TimeoutError:
            continue
    raise AssertionError("the GCS never heard the agent")


def beacons(gcs: Endpoint, agents: list[Endpoint]) -> None:
    """1 Hz beacons both ways, as the GCS and companions run them."""
    from acw.link import codec

    gcs.every(gcs.timings.beacon_period, lambda: gcs.broadcast(codec.make("ACW_PLANNER_BEACON", plan_version=1)))
    for a in agents:
        a.every(a.timings.beacon_period, lambda a=a: a.send(codec.make("ACW_AGENT_BEACON", agent_id=f"uav_{a.sysid}")))
