"""Acknowledged messages: retried until acknowledged, delivered once, give up on a lost peer."""

from __future__ import annotations

import asyncio
import math

import pytest

from acw.link import COMPANION_COMPID, Endpoint, PeerLost, codec

from .conftest import GCS, LOCAL, beacons, introduce, timings_for


@pytest.mark.parametrize("loss", [0.0, 0.3, 0.5])
async def test_acked_messages_arrive_exactly_once(make_endpoints, loss):
    gcs, (agent,), relay = await make_endpoints(loss_up=loss, loss_down=loss, seed=3, timings=timings_for(loss))
    beacons(gcs, [agent])
    got = []
    gcs.subscribe("ACW_TASK_RESULT", lambda m: got.append(codec.text(m, "task_id")))
    gcs.subscribe("ACW_BATTERY_ENOUGH", lambda m: got.append(f"battery {m.enough}"))
    sends = [agent.send_acked(codec.make("ACW_TASK_RESULT", task_id=f"t{i}", outcome=i % 3, cause="battery"), GCS)
             for i in range(20)]
    sends.append(agent.send_acked(codec.make("ACW_BATTERY_ENOUGH", enough=0, remaining=0.2, required=0.3), GCS))
    await asyncio.wait_for(asyncio.gather(*sends), 60)
    assert sorted(got) == sorted([f"t{i}" for i in range(20)] + ["battery 0"])
    if loss:
        assert agent.stats.retries > 0


async def test_images_taken_arrive_once_each_at_30_percent_loss(make_endpoints):
    """ACW_IMAGE_TAKEN (companion → GCS, acknowledged): every image arrives exactly once, its
    waypoint within a millimetre of the planned one (float32 on the wire)."""
    gcs, (agent,), relay = await make_endpoints(loss_up=0.3, loss_down=0.3, seed=5)
    beacons(gcs, [agent])
    got: list[tuple] = []
    gcs.subscribe("ACW_IMAGE_TAKEN", lambda m: got.append((codec.text(m, "task_id"), m.queue_version, m.time_usec,
                                                           (m.wp_x, m.wp_y, m.wp_z), (m.x, m.y, m.z))))
    planned = [(10.1 * i, -3.3 + i, 2.7) for i in range(12)]
    sends = [agent.send_acked(codec.make("ACW_IMAGE_TAKEN", task_id="task_2", queue_version=7, time_usec=i,
                                         wp_x=w[0], wp_y=w[1], wp_z=w[2], x=w[0] + 0.2, y=w[1], z=w[2]), GCS)
             for i, w in enumerate(planned)]
    await asyncio.wait_for(asyncio.gather(*sends), 60)
    assert sorted(g[2] for g in got) == list(range(12))  # once each
    for task, version, i, wp, pos in got:
        assert (task, version) == ("task_2", 7)
        assert math.dist(wp, planned[i]) < 1e-3 and math.dist(pos, (planned[i][0] + 0.2, *planned[i][1:])) < 1e-3
    assert relay.dropped > 0 and agent.stats.retries > 0


async def test_duplicates_after_retries_are_ignored(make_endpoints):
    """Every ACK is lost on the way back: the sender retries, the receiver sees copies."""
    gcs, (agent,), relay = await make_endpoints(loss_up=0.0, loss_down=1.0)
    got = []
    gcs.subscribe("ACW_TASK_RESULT", lambda m: got.append(m.ack_seq))
    send = asyncio.ensure_future(agent.send_acked(codec.make("ACW_TASK_RESULT", task_id="t1"), GCS))
    while gcs.stats.duplicates < 3:
        await asyncio.wait_for(_next_frame(gcs), 5)
    relay.loss_down = 0.0  # the link heals: the next ACK gets through
    await asyncio.wait_for(send, 10)
    assert len(got) == 1 and gcs.stats.duplicates >= 3


async def _next_frame(ep: Endpoint) -> None:
    """Resolves on the next datagram the endpoint handles (dispatched or not)."""
    fut = asyncio.get_running_loop().create_future()
    real = ep._datagram

    def spy(data, addr):
        real(data, addr)
        if not fut.done():
            fut.set_result(None)

    ep._datagram = spy  # type: ignore[method-assign]
    try:
        await fut
    finally:
        ep._datagram = real  # type: ignore[method-assign]


async def test_both_directions_and_tools(make_endpoints):
    """GCS → companion (permission grant, mission over) and tool → GCS (cancel) are acked too."""
    gcs, (agent, tool), _ = await make_endpoints(agents=2)
    await introduce(gcs, agent)
    got = []
    agent.subscribe("ACW_PERMISSION_GRANT", lambda m: got.append(("grant", codec.text(m, "task_id"), m.granted)))
    agent.subscribe("ACW_MISSION_OVER", lambda m: got.append(("over", codec.text(m, "reason"))))
    gcs.subscribe("ACW_TASK_CANCEL", lambda m: got.append(("cancel", codec.text(m, "task_id"))))
    peer = (agent.sysid, agent.compid)
    await gcs.send_acked(codec.make("ACW_PERMISSION_GRANT", task_id="deliver_1", granted=1), peer)
    await gcs.send_acked(codec.make("ACW_MISSION_OVER", reason="operator"), peer)
    await tool.send_acked(codec.make("ACW_TASK_CANCEL", task_id="task_9", request_id=5), GCS)
    assert got == [("grant", "deliver_1", 1), ("over", "operator"), ("cancel", "task_9")]


async def test_restarted_sender_is_not_taken_for_duplicates(make_endpoints, key, clock):
    gcs, (agent,), _ = await make_endpoints()
    got = []
    gcs.subscribe("ACW_TASK_RESULT", lambda m: got.append(codec.text(m, "task_id")))
    await agent.send_acked(codec.make("ACW_TASK_RESULT", task_id="before"), GCS)
    await agent.close()
    again = await Endpoint.client(gcs.local_address, bind=LOCAL, sysid=1, compid=COMPANION_COMPID,
                                  signing_key=key, clock=clock)
    try:
        await again.send_acked(codec.make("ACW_TASK_RESULT", task_id="after"), GCS)
    finally:
        await again.close()
    assert got == ["before", "after"]


async def test_lost_peer_raises(make_endpoints):
    gcs, (agent,), _ = await make_endpoints()
    await introduce(gcs, agent)
    peer = (agent.sysid, agent.compid)
    await agent.close()
    t0 = gcs.clock.now()
    with pytest.raises(PeerLost):
        await asyncio.wait_for(gcs.send_acked(codec.make("ACW_MISSION_OVER"), peer), 10)
    assert gcs.clock.now() - t0 >= gcs.timings.loss_timeout * 0.9
    assert gcs.stats.retries >= 4  # backed off, but kept trying for the whole time-out


async def test_client_with_no_gcs_raises(make_endpoints, clock, key):
    tool = await Endpoint.client(("127.0.0.1", 9), bind=LOCAL, sysid=250, compid=190, signing_key=key, clock=clock)
    try:
        with pytest.raises(PeerLost):
            await asyncio.wait_for(tool.send_acked(codec.make("ACW_TASK_CANCEL", task_id="x"), GCS), 10)
    finally:
        await tool.close()


async def test_timeout_and_non_acked_messages(make_endpoints):
    gcs, (agent,), _ = await make_endpoints()
    with pytest.raises(TimeoutError):
        await agent.send_acked(codec.make("ACW_TASK_RESULT", task_id="t"), (9, 9), timeout=0.5)
    with pytest.raises(ValueError):
        await agent.send_acked(codec.make("ACW_AGENT_BEACON"), GCS)


def test_rtt_estimator_bounds_retry_intervals():
    from acw.link.reliable import RttEstimator

    est = RttEstimator()
    assert est.rto(0.25, 0.01) == 0.25  # no sample yet: the configured retry
    for _ in range(20):
        est.sample(0.002)
    assert 0.002 <= est.srtt < 0.003 and est.rto(0.25, 0.01) == 0.01  # floor: min_wall
    for _ in range(50):
        est.sample(0.1)
    assert 0.1 < est.rto(0.25, 0.01) <= 0.25  # never above the configured retry


async def test_backoff_is_flat_then_grows_to_the_cap(make_endpoints):
    from acw.link.reliable import FLAT_TRIES, backoff_delays

    gcs, _, _ = await make_endpoints(agents=0)
    d = backoff_delays(gcs, (1, 191))
    got = [next(d) for _ in range(12)]
    base = gcs.clock.wall(gcs.timings.retry)
    assert got[:FLAT_TRIES] == [base] * FLAT_TRIES
    assert got[FLAT_TRIES] == base * gcs.timings.backoff
    assert got[-1] == gcs.clock.wall(gcs.timings.retry_max)


async def test_the_ack_goes_out_after_the_handler_has_run(make_endpoints):
    """What a handler stores is stored before the sender hears the message arrived: the
    receiver sends ACW_ACK only once its handlers are done (a kill -9 between the two loses
    nothing the sender believes delivered). The GCS's sends are watched, not replaced."""
    gcs, (agent,), relay = await make_endpoints(loss_up=0, loss_down=0, seed=1, timings=timings_for(0))
    beacons(gcs, [agent])
    order: list[str] = []
    send = gcs.send

    def watched(msg, *args, **kw):
        if msg.get_type() == "ACW_ACK":
            order.append("ack")
        return send(msg, *args, **kw)

    gcs.send = watched  # type: ignore[method-assign]
    gcs.subscribe("ACW_TASK_RESULT", lambda m: order.append("handler"))
    await asyncio.wait_for(agent.send_acked(codec.make("ACW_TASK_RESULT", task_id="t1", outcome=0), GCS), 30)
    assert order[:2] == ["handler", "ack"]
