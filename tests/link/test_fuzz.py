"""Garbage, mutated frames and well-formed nonsense never raise out of the link layer."""

from __future__ import annotations

import asyncio
import random
import socket

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acw.dialect import MESSAGE_IDS, mavlink
from acw.link import COMPANION_COMPID, GCS_COMPID, GCS_SYSID, Endpoint, ListTransfers, codec
from acw.link.signing import Signer

from .conftest import LOCAL


def valid_frames(key: bytes | None, rng: random.Random) -> list[bytes]:
    out = []
    for name in sorted(MESSAGE_IDS):
        tx = mavlink.MAVLink(None, srcSystem=rng.randrange(256), srcComponent=rng.randrange(256))
        if key:
            Signer(key).setup(tx, rng.randrange(256))
            Signer(key).stamp(tx)
        out.append(bytes(codec.make(name).pack(tx)))
    return out


def nonsense_frames(key: bytes | None, rng: random.Random, n: int) -> list[bytes]:
    """Frames with a valid CRC (and signature) around random payloads: they reach the handlers."""
    out = []
    classes = [mavlink.mavlink_map[i] for i in MESSAGE_IDS.values()] + [mavlink.MAVLink_heartbeat_message]
    for _ in range(n):
        cls = rng.choice(classes)
        tx = mavlink.MAVLink(None, srcSystem=rng.randrange(256), srcComponent=rng.randrange(256))
        if key:
            s = Signer(key)
            s.setup(tx, rng.randrange(256))
            s.stamp(tx)
        payload = bytes(rng.randrange(256) for _ in range(rng.randrange(1, cls.unpacker.size + 1)))
        msg = cls.__new__(cls)
        mavlink.MAVLink_message.__init__(msg, cls.id, cls.msgname)
        out.append(bytes(msg._pack(tx, cls.crc_extra, payload)))
    return out


def mutate(frame: bytes, rng: random.Random) -> bytes:
    b = bytearray(frame)
    for _ in range(rng.randrange(1, 4)):
        op = rng.randrange(4)
        if op == 0 and b:
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
        elif op == 1 and b:
            del b[rng.randrange(len(b)):]
        elif op == 2:
            b[rng.randrange(len(b) + 1):0] = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 20)))
        else:
            b += frame
    return bytes(b)


@pytest.fixture(params=["signed", "insecure"])
async def target(request, key, clock):
    k = key if request.param == "signed" else None
    ep = await Endpoint.server(LOCAL, sysid=GCS_SYSID, compid=GCS_COMPID, signing_key=k, clock=clock)
    xfer = ListTransfers(ep)  # so nonsense list messages reach real handlers
    ep.subscribe(None, lambda m: codec.fields(m))
    yield ep, k
    xfer.close()
    await ep.close()


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=600))
async def test_random_datagrams(target, data):
    ep, _ = target
    ep._receive(data, ("127.0.0.1", 9))  # no safety net: the parse path itself must not raise
    assert ep.stats.internal_errors == 0


async def test_mutated_and_nonsense_frames(target):
    ep, key = target
    rng = random.Random(11)
    frames = valid_frames(key, rng)
    batch = [mutate(rng.choice(frames), rng) for _ in range(3000)] + nonsense_frames(key, rng, 3000)
    for f in batch:
        ep._receive(f, ("127.0.0.1", rng.randrange(1, 65535)))
    await asyncio.sleep(0)  # let handler tasks run
    assert ep.stats.internal_errors == 0 and ep.stats.handler_errors == 0
    assert ep.stats.bad_frames > 0


async def test_over_a_real_socket(target, key, clock):
    """The same over UDP, then a legitimate client still gets through."""
    ep, k = target
    rng = random.Random(12)
    frames = valid_frames(k, rng)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        for i in range(500):
            s.sendto(mutate(rng.choice(frames), rng) if i % 2 else bytes(rng.randrange(256) for _ in range(rng.randrange(1, 300))),
                     ep.local_address)
        ok = await Endpoint.client(ep.local_address, bind=LOCAL, sysid=1, compid=COMPANION_COMPID, signing_key=k,
                                   clock=clock)
        try:
            # (the burst may overflow the socket's receive buffer, so a first beacon can be lost)
            got = ep.expect("ACW_AGENT_BEACON", lambda m: codec.text(m, "agent_id") == "legit")
            for _ in range(50):
                ok.send(codec.make("ACW_AGENT_BEACON", agent_id="legit"))
                done, _ = await asyncio.wait([got], timeout=0.1)
                if done:
                    break
            assert got.done()
        finally:
            await ok.close()
    finally:
        s.close()
    assert ep.stats.internal_errors == 0 and ep.stats.datagrams_in > 100
