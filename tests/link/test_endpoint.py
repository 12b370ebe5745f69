"""The endpoint: peers keyed by (sysid, compid), replies to the right address, link health."""

from __future__ import annotations

import asyncio
import socket

import pytest

from acw.dialect import mavlink
from acw.link import COMPANION_COMPID, Endpoint, UnknownPeer, codec
from acw.link.signing import Signer

from .conftest import GCS, LOCAL, introduce


def free_port_on_both(hosts=("127.0.0.1", "127.0.0.2")) -> int:
    for _ in range(50):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.bind((hosts[0], 0))
        port = s.getsockname()[1]
        s.close()
        try:
            t = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            t.bind((hosts[1], port))
            t.close()
            return port
        except OSError:
            continue
    pytest.skip("no port free on both loopback addresses")


async def test_two_peers_same_port_different_sysids_kept_apart(make_endpoints, key, clock):
    gcs, _, _ = await make_endpoints(agents=0)
    port = free_port_on_both()
    a = await Endpoint.client(gcs.local_address, bind=("127.0.0.1", port), sysid=1, compid=COMPANION_COMPID,
                              signing_key=key, clock=clock)
    b = await Endpoint.client(gcs.local_address, bind=("127.0.0.2", port), sysid=2, compid=COMPANION_COMPID,
                              signing_key=key, clock=clock)
    try:
        await introduce(gcs, a)
        await introduce(gcs, b)
        assert gcs.peers[(1, 191)].address == ("127.0.0.1", port)
        assert gcs.peers[(2, 191)].address == ("127.0.0.2", port)
        got_a, got_b = a.expect("ACW_PLANNER_BEACON"), b.expect("ACW_PLANNER_BEACON")
        gcs.send(codec.make("ACW_PLANNER_BEACON", plan_version=11, target_system=1), (1, 191))
        gcs.send(codec.make("ACW_PLANNER_BEACON", plan_version=22, target_system=2), (2, 191))
        assert (await asyncio.wait_for(got_a, 5)).plan_version == 11
        assert (await asyncio.wait_for(got_b, 5)).plan_version == 22
    finally:
        await a.close()
        await b.close()


async def test_two_sysids_behind_one_address(make_endpoints, key):
    """A router (or a test rig) speaking for two vehicles from one socket: two peers."""
    gcs, _, _ = await make_endpoints(agents=0)
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(LOCAL)
    sock.setblocking(False)
    try:
        for sysid in (3, 4):
            tx = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=191)
            Signer(key).setup(tx, 0)
            Signer(key).stamp(tx)
            heard = gcs.expect("ACW_AGENT_BEACON", lambda m, s=sysid: m.get_srcSystem() == s)
            sock.sendto(codec.make("ACW_AGENT_BEACON", agent_id=f"uav_{sysid}").pack(tx), gcs.local_address)
            await asyncio.wait_for(heard, 5)
        assert gcs.peers[(3, 191)].address == gcs.peers[(4, 191)].address == sock.getsockname()
        gcs.send(codec.make("ACW_PLANNER_BEACON", target_system=4, plan_version=4), (4, 191))
        data = await asyncio.wait_for(asyncio.get_running_loop().sock_recv(sock, 1024), 5)
        rx = mavlink.MAVLink(None)
        (m,) = rx.parse_buffer(data)
        assert (m.target_system, m.plan_version) == (4, 4)
    finally:
        sock.close()


async def test_restarted_peer_on_new_address_is_followed(make_endpoints, key, clock):
    gcs, (agent,), _ = await make_endpoints()
    await introduce(gcs, agent)
    old = gcs.peers[(1, 191)].address
    await agent.close()
    again = await Endpoint.client(gcs.local_address, bind=LOCAL, sysid=1, compid=COMPANION_COMPID,
                                  signing_key=key, clock=clock)
    try:
        await introduce(gcs, again)
        assert gcs.peers[(1, 191)].address == again.local_address != old
        assert gcs.stats.address_changes == 1
        got = again.expect("ACW_PLANNER_BEACON")
        gcs.send(codec.make("ACW_PLANNER_BEACON", plan_version=5), (1, 191))
        assert (await asyncio.wait_for(got, 5)).plan_version == 5
    finally:
        await again.close()


async def test_peer_lost_after_timeout_and_found_again(make_endpoints):
    gcs, (agent,), _ = await make_endpoints()
    lost, found = asyncio.Queue(), asyncio.Queue()
    gcs.on_peer_lost(lambda p: lost.put_nowait(p.key))
    gcs.on_peer_found(lambda p: found.put_nowait(p.key))
    await introduce(gcs, agent)
    assert await asyncio.wait_for(found.get(), 5) == (1, 191)
    t0 = gcs.clock.now()
    assert await asyncio.wait_for(lost.get(), 5) == (1, 191)
    assert gcs.clock.now() - t0 >= gcs.timings.loss_timeout * 0.9
    assert not gcs.is_alive((1, 191)) and gcs.stats.peers_lost == 1
    await introduce(gcs, agent)
    assert await asyncio.wait_for(found.get(), 5) == (1, 191)
    assert gcs.is_alive((1, 191))


async def test_messages_for_someone_else_are_not_dispatched(make_endpoints):
    gcs, (agent,), _ = await make_endpoints()
    await introduce(gcs, agent)
    got = []
    agent.subscribe("ACW_PLANNER_BEACON", lambda m: got.append(m.plan_version))
    done = agent.expect("ACW_PLANNER_BEACON", lambda m: m.plan_version == 3)
    gcs.send(codec.make("ACW_PLANNER_BEACON", plan_version=1, target_system=9), (1, 191))
    gcs.send(codec.make("ACW_PLANNER_BEACON", plan_version=2, target_system=1, target_component=1), (1, 191))
    gcs.send(codec.make("ACW_PLANNER_BEACON", plan_version=3, target_system=1), (1, 191))
    await asyncio.wait_for(done, 5)
    assert got == [3] and agent.stats.not_for_us == 2


async def test_handler_errors_are_counted_not_raised(make_endpoints):
    gcs, (agent,), _ = await make_endpoints()

    def bad(msg):
        raise RuntimeError("subscriber bug")

    async def bad_async(msg):
        raise RuntimeError("async subscriber bug")

    gcs.subscribe("ACW_AGENT_BEACON", bad)
    gcs.subscribe(None, bad_async)
    await introduce(gcs, agent)
    got = gcs.expect("ACW_AGENT_BEACON")
    agent.send(codec.make("ACW_AGENT_BEACON", agent_id="uav_1"))
    await asyncio.wait_for(got, 5)
    await asyncio.sleep(0)  # let the async handler's task run
    assert gcs.stats.handler_errors >= 2 and gcs.stats.internal_errors == 0


async def test_wait_for_times_out_in_sim_time(make_endpoints):
    gcs, _, _ = await make_endpoints(agents=0)
    t0 = gcs.clock.now()
    with pytest.raises(TimeoutError):
        await gcs.wait_for("ACW_AGENT_BEACON", timeout=2.0)
    assert 1.9 <= gcs.clock.now() - t0 < 4


async def test_send_to_unknown_peer_raises(make_endpoints):
    gcs, _, _ = await make_endpoints(agents=0)
    with pytest.raises(UnknownPeer):
        gcs.send(codec.make("ACW_PLANNER_BEACON"), (9, 191))


async def test_broadcast_reaches_every_alive_companion(make_endpoints):
    gcs, agents, _ = await make_endpoints(agents=3)
    for a in agents:
        await introduce(gcs, a)
    waits = [a.expect("ACW_MISSION_OVER") for a in agents]
    assert gcs.broadcast(codec.make("ACW_HUMAN_POSE", human_id="h1", x=1.0), compid=COMPANION_COMPID) == 3
    assert gcs.broadcast(codec.make("ACW_MISSION_OVER", reason="done")) == 3
    for w in waits:
        assert codec.text(await asyncio.wait_for(w, 5), "reason") == "done"


async def test_beacons_every_period(make_endpoints):
    gcs, (agent,), _ = await make_endpoints()
    await introduce(gcs, agent)
    times = []
    agent.subscribe("ACW_PLANNER_BEACON", lambda m: times.append(agent.clock.now()))
    gcs.every(1.0, lambda: gcs.broadcast(codec.make("ACW_PLANNER_BEACON")))
    while len(times) < 4:
        await agent.wait_for("ACW_PLANNER_BEACON", timeout=5)
    gaps = [b - a for a, b in zip(times, times[1:])]
    # On the period's grid: one late beacon (a busy machine) makes the next gap short, so
    # judge the mean period and that none was skipped, not each gap.
    assert 0.8 < (times[-1] - times[0]) / len(gaps) < 1.25, gaps
    assert max(gaps) < 1.9, gaps
    assert GCS in agent.peers


async def test_close_from_a_handler(make_endpoints):
    gcs, (agent,), _ = await make_endpoints()
    closed = asyncio.Event()

    async def on_beacon(msg):
        await gcs.close()
        closed.set()

    gcs.subscribe("ACW_AGENT_BEACON", on_beacon)
    agent.send(codec.make("ACW_AGENT_BEACON", agent_id="uav_1"))
    await asyncio.wait_for(closed.wait(), 5)
    assert gcs.closed
    gcs.send_to(codec.make("ACW_AGENT_BEACON"), agent.local_address)  # a closed endpoint sends nothing, quietly
