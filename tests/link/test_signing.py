"""Signing: strangers, unsigned frames and replays get nothing in; pymavlink interoperates.
The first tests check Signer and Verifier alone (as the SITL stub uses them, without an endpoint)."""

from __future__ import annotations

import asyncio
import socket

import pytest
from pymavlink import mavutil

from acw.dialect import mavlink
from acw.link import COMPANION_COMPID, GCS_COMPID, GCS_SYSID, Endpoint, codec
from acw.link import signing as signing_mod
from acw.link.signing import Signer, Verdict, Verifier

from .conftest import LOCAL, introduce

WRONG = bytes(range(32))


async def send_burst(ep: Endpoint, n: int = 20) -> None:
    for i in range(n):
        ep.send(codec.make("ACW_AGENT_BEACON", agent_id="intruder", queue_version=i))


async def witness(receiver: Endpoint, key: bytes, clock) -> None:
    """Return once `receiver` has handled every datagram sent to it before this call: a signed
    frame sent now is queued behind them on its socket (loopback delivers in order), so when
    it is dispatched, the earlier ones have been processed."""
    w = await Endpoint.client(receiver.local_address, bind=LOCAL, sysid=99, compid=COMPANION_COMPID,
                              signing_key=key, clock=clock)
    try:
        got = receiver.expect("ACW_AGENT_BEACON", lambda m: m.get_srcSystem() == 99)
        w.send(codec.make("ACW_AGENT_BEACON", agent_id="witness"))
        await asyncio.wait_for(got, 5)
    finally:
        await w.close()


def _heartbeat(key: bytes | None, link_id: int = 3) -> tuple[bytes, object]:
    mav = mavlink.MAVLink(None, 255, 190)
    if key:
        Signer(key).setup(mav, link_id)
    return mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(mav), mav


def test_verifier_verdicts_and_counts(key):
    ver = Verifier(key)
    frame, _ = _heartbeat(key)
    assert ver.check(frame, 255, 190) is Verdict.OK
    assert ver.check(frame, 255, 190) is Verdict.REPLAY
    forged = bytearray(frame)
    forged[-1] ^= 0xFF
    assert ver.check(forged, 255, 190) is Verdict.BAD_SIGNATURE
    assert ver.check(_heartbeat(WRONG)[0], 255, 190) is Verdict.BAD_SIGNATURE
    assert ver.check(_heartbeat(None)[0], 255, 190) is Verdict.UNSIGNED
    assert ver.counts == {Verdict.OK: 1, Verdict.REPLAY: 1, Verdict.BAD_SIGNATURE: 2, Verdict.UNSIGNED: 1}


def test_verifier_forged_future_timestamp_does_not_lock_out_the_stream(key):
    ver = Verifier(key)
    frame, mav = _heartbeat(key)
    assert ver.check(frame, 255, 190) is Verdict.OK
    forged = bytearray(frame)
    forged[-12:-6] = (signing_mod.now_ticks() + 10**9).to_bytes(6, "little")
    assert ver.check(forged, 255, 190) is Verdict.BAD_SIGNATURE
    nxt = mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(mav)
    assert ver.check(nxt, 255, 190) is Verdict.OK


def test_signer_setup_stamps_and_stamps_never_go_back(key):
    """A packer set up and never stamped again (pymavlink counts up) is accepted; stamping
    after pymavlink counted past the clock does not step back (that would read as a replay)."""
    mav = mavlink.MAVLink(None, 255, 190)
    signer = Signer(key)
    signer.setup(mav, 1)
    assert abs(mav.signing.timestamp - signing_mod.now_ticks()) < signing_mod.TICKS_PER_SECOND
    ahead = mav.signing.timestamp + 10 * signing_mod.TICKS_PER_SECOND
    mav.signing.timestamp = ahead  # as after 1,000,000 frames packed without stamping
    signer.stamp(mav)
    assert mav.signing.timestamp >= ahead


async def test_wrong_key_gets_nothing_in(make_endpoints, key, clock):
    gcs, (agent,), _ = await make_endpoints(agent_key=WRONG)
    seen = []
    gcs.subscribe(None, seen.append)
    await send_burst(agent)
    await witness(gcs, key, clock)
    assert [m for m in seen if m.get_srcSystem() != 99] == [] and list(gcs.peers) == [(99, 191)]
    assert gcs.stats.bad_signature == 20 and gcs.stats.frames_in == 1


async def test_unsigned_gets_nothing_in(make_endpoints, key, clock):
    gcs, (agent,), _ = await make_endpoints(agent_key=None)
    seen = []
    gcs.subscribe(None, seen.append)
    await send_burst(agent)
    await witness(gcs, key, clock)
    assert [m for m in seen if m.get_srcSystem() != 99] == [] and list(gcs.peers) == [(99, 191)]
    assert gcs.stats.unsigned == 20 and gcs.stats.frames_in == 1


async def test_gcs_frames_with_wrong_key_are_refused_by_the_companion(make_endpoints, key, clock):
    gcs, (agent,), _ = await make_endpoints(gcs_key=WRONG)
    seen = []
    agent.subscribe(None, seen.append)
    # The GCS cannot authenticate the agent, so it never learns an address: talk by address.
    gcs.send_to(codec.make("ACW_PLANNER_BEACON", plan_version=1), agent.local_address)
    gcs.send_to(codec.make("ACW_MISSION_OVER", reason="forged"), agent.local_address)
    await witness(agent, key, clock)
    assert agent.stats.bad_signature == 2 and [m.get_srcSystem() for m in seen] == [99]


async def test_right_key_works_and_frames_are_signed(make_endpoints, key):
    gcs, (agent,), _ = await make_endpoints()
    got = gcs.expect("ACW_AGENT_BEACON")
    agent.send(codec.make("ACW_AGENT_BEACON", agent_id="uav_1"))
    m = await asyncio.wait_for(got, 5)
    raw = m.get_msgbuf()
    assert raw[2] & signing_mod.IFLAG_SIGNED and len(raw) > 13
    assert gcs.stats.unsigned == gcs.stats.bad_signature == gcs.stats.replayed == 0


class Capture(asyncio.DatagramProtocol):
    def __init__(self) -> None:
        self.frames: list[bytes] = []

    def datagram_received(self, data: bytes, addr) -> None:
        self.frames.append(data)


async def capture_frames(key, clock, n: int = 10) -> list[bytes]:
    """Frames a legitimate companion signed, as an eavesdropper on the radio would record them."""
    loop = asyncio.get_running_loop()
    cap = Capture()
    tr, _ = await loop.create_datagram_endpoint(lambda: cap, local_addr=LOCAL)
    agent = await Endpoint.client(tr.get_extra_info("sockname")[:2], bind=LOCAL, sysid=1, compid=COMPANION_COMPID,
                                  signing_key=key, clock=clock)
    for i in range(n):
        agent.send(codec.make("ACW_TASK_RESULT", task_id=f"t{i}", ack_seq=i, target_system=GCS_SYSID))
    while len(cap.frames) < n:  # loopback delivers at once; this only yields to the loop
        await asyncio.sleep(0)
    await agent.close()
    tr.close()
    return cap.frames


async def test_replayed_frames_are_refused(make_endpoints, key, clock):
    frames = await capture_frames(key, clock)
    gcs, _, _ = await make_endpoints(agents=0)
    results = []
    gcs.subscribe("ACW_TASK_RESULT", lambda m: results.append(codec.text(m, "task_id")))
    first = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    attacker = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        first.bind(LOCAL)
        for f in frames:  # the original delivery
            first.sendto(f, gcs.local_address)
        await witness(gcs, key, clock)
        assert results == [f"t{i}" for i in range(10)]
        addr = gcs.peers[(1, COMPANION_COMPID)].address
        for f in frames * 2:  # replays, from the attacker's own address
            attacker.sendto(f, gcs.local_address)
        await witness(gcs, key, clock)
        assert gcs.stats.replayed == 20 and len(results) == 10
        assert gcs.peers[(1, COMPANION_COMPID)].address == addr  # replays never move a peer
    finally:
        first.close()
        attacker.close()


async def test_old_frames_refused_by_a_fresh_endpoint(make_endpoints, key, clock, monkeypatch):
    """After a restart the stream table is empty; frames older than a minute are still refused."""
    frames = await capture_frames(key, clock, n=3)
    later = signing_mod.now_ticks() + 61 * signing_mod.TICKS_PER_SECOND
    monkeypatch.setattr(signing_mod, "now_ticks", lambda: later)
    gcs, _, _ = await make_endpoints(agents=0)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        for f in frames:
            s.sendto(f, gcs.local_address)
        await witness(gcs, key, clock)
        assert gcs.stats.replayed == 3 and gcs.stats.frames_in == 1
    finally:
        s.close()


async def test_forged_future_timestamp_does_not_lock_out_the_real_sender(make_endpoints, key):
    """pymavlink's own check would record the forged timestamp before checking the signature."""
    gcs, (agent,), _ = await make_endpoints()
    await introduce(gcs, agent)
    tx = mavlink.MAVLink(None, srcSystem=1, srcComponent=COMPANION_COMPID)
    s = Signer(WRONG)
    s.setup(tx, 0)
    tx.signing.timestamp = signing_mod.now_ticks() + 10**12
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.sendto(codec.make("ACW_AGENT_BEACON", agent_id="forged").pack(tx), gcs.local_address)
        got = gcs.expect("ACW_AGENT_BEACON", lambda m: codec.text(m, "agent_id") == "real")
        for _ in range(3):
            agent.send(codec.make("ACW_AGENT_BEACON", agent_id="real"))
        await asyncio.wait_for(got, 5)
    finally:
        sock.close()


async def test_unsigned_autopilot_accepted_by_policy(key, clock):
    """A stock PX4 cannot sign: a GCS may let its telemetry (compid 1) in, and nothing else."""
    gcs = await Endpoint.server(LOCAL, sysid=GCS_SYSID, compid=GCS_COMPID, signing_key=key, clock=clock,
                                accept_unsigned=lambda sysid, compid, msgid: compid == 1)
    px4 = await Endpoint.client(gcs.local_address, bind=LOCAL, sysid=1, compid=1, signing_key=None, clock=clock)
    fake = await Endpoint.client(gcs.local_address, bind=LOCAL, sysid=1, compid=191, signing_key=None, clock=clock)
    try:
        got = gcs.expect("HEARTBEAT")
        fake.send(codec.make("ACW_AGENT_BEACON", agent_id="x"))
        px4.send(mavlink.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3))
        m = await asyncio.wait_for(got, 5)
        assert m.get_srcComponent() == 1
        await witness(gcs, key, clock)
        assert gcs.stats.unsigned == 1 and (1, 191) not in gcs.peers
    finally:
        for e in (px4, fake, gcs):
            await e.close()


def mavutil_exchange(port: int, key: bytes | None) -> tuple[int, int]:
    """A plain pymavlink client (common dialect): sends HEARTBEATs, waits for the answer."""
    conn = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=42, source_component=1,
                                      dialect="common")
    try:
        if key:
            conn.setup_signing(key, sign_outgoing=True)
        for _ in range(50):
            conn.mav.heartbeat_send(2, 12, 0, 0, 3)
            m = conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.1)
            if m:
                return m.get_srcSystem(), m.get_srcComponent()
        raise AssertionError("no HEARTBEAT back from the acw endpoint")
    finally:
        conn.close()


@pytest.mark.parametrize("signed", [False, True])
async def test_interop_with_plain_pymavlink(clock, key, signed):
    """--insecure: unsigned pymavlink talks to us; signed: pymavlink's own signing works too."""
    gcs = await Endpoint.server(LOCAL, sysid=GCS_SYSID, compid=GCS_COMPID, signing_key=key if signed else None,
                                clock=clock)
    gcs.subscribe("HEARTBEAT", lambda m: gcs.send(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3),
                                                  (m.get_srcSystem(), m.get_srcComponent())))
    try:
        src = await asyncio.to_thread(mavutil_exchange, gcs.local_address[1], key if signed else None)
        assert src == (GCS_SYSID, GCS_COMPID)
        assert (42, 1) in gcs.peers
    finally:
        await gcs.close()
