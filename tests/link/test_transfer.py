"""List transfers over a real lossy UDP relay: whole or not at all, newest wins."""

from __future__ import annotations

import asyncio
import random

import pytest

from acw.dialect import mavlink
from acw.link import ListTransfers, Superseded, codec
from acw.tasks import Assignment, Task, TaskType

from .conftest import GCS, beacons, introduce, timings_for


def big_inspection(n: int = 500, seed: int = 0) -> Assignment:
    rng = random.Random(seed)
    wps = tuple((rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(1, 30)) for _ in range(n))
    task = Task("inspect_big", TaskType.INSPECT, waypoints=wps)
    return Assignment(task, agents=("uav_1", "uav_2", "uav_3"), waypoints=wps[::3])


def queue_of(n: int, seed: int = 1) -> list[Assignment]:
    rng = random.Random(seed)
    out = []
    for i in range(n):
        kind = i % 3
        if kind == 0:
            wps = tuple((rng.random() * 50, rng.random() * 50, 5.0 + i) for _ in range(rng.randint(1, 25)))
            out.append(Assignment(Task(f"task_{i}", TaskType.INSPECT, waypoints=wps), agents=("uav_1",), waypoints=wps))
        elif kind == 1:
            out.append(Assignment(Task(f"task_{i}", TaskType.MONITOR, human="human_target_1", distance=1.5 + i / 7,
                                       number=2), agents=("uav_1", "uav_2"), formation="pair", slot=i % 2))
        else:
            out.append(Assignment(Task(f"task_{i}", TaskType.DELIVER, tool="hammer", human="human_target_2")))
    return out


async def transfer_queue(make_endpoints, entries, loss_up, loss_down, seed=1):
    gcs, (agent,), relay = await make_endpoints(loss_up=loss_up, loss_down=loss_down, seed=seed,
                                                timings=timings_for(max(loss_up, loss_down)))
    beacons(gcs, [agent])
    await introduce(gcs, agent)
    g, a = ListTransfers(gcs), ListTransfers(agent)
    got: list = []
    arrived = asyncio.Event()

    def on_queue(peer, version, payload):
        got.append((peer, version, payload))
        arrived.set()

    a.on_queue(on_queue)
    await asyncio.wait_for(g.send_queue((agent.sysid, agent.compid), 42, entries), 60)
    await asyncio.wait_for(arrived.wait(), 10)
    return got, gcs, agent, relay


LOSSES = [(0.0, 0.0), (0.3, 0.0), (0.0, 0.3), (0.3, 0.3), (0.5, 0.0), (0.0, 0.5), (0.5, 0.5)]


@pytest.mark.parametrize("loss_up,loss_down", LOSSES)
async def test_500_waypoint_task_arrives_whole(make_endpoints, loss_up, loss_down):
    entry = big_inspection()
    got, gcs, agent, relay = await transfer_queue(make_endpoints, [entry], loss_up, loss_down)
    assert got == [(GCS, 42, [entry])]
    if relay and (loss_up or loss_down):
        assert relay.dropped > 0


@pytest.mark.parametrize("loss_up,loss_down", LOSSES)
async def test_50_task_queue_arrives_whole(make_endpoints, loss_up, loss_down):
    entries = queue_of(50)
    got, *_ = await transfer_queue(make_endpoints, entries, loss_up, loss_down, seed=7)
    assert len(got) == 1 and got[0][2] == entries


async def test_empty_queue(make_endpoints):
    got, *_ = await transfer_queue(make_endpoints, [], 0, 0)
    assert got == [(GCS, 42, [])]


async def test_lost_ack_is_repaired_and_delivered_once(make_endpoints):
    """The sender re-sends COUNT when the ACK is lost; the receiver re-acks without re-delivering."""
    gcs, (agent,), _ = await make_endpoints()
    await introduce(gcs, agent)
    g, a = ListTransfers(gcs), ListTransfers(agent)
    got = []
    a.on_queue(lambda p, v, e: got.append(v))
    # Drop the agent's first ACW_LIST_ACK on the way out.
    real_send = agent.send
    dropped = []

    def send(msg, peer=None):
        if msg.get_type() == "ACW_LIST_ACK" and not dropped:
            dropped.append(msg)
            return
        real_send(msg, peer)

    agent.send = send  # type: ignore[method-assign]
    await asyncio.wait_for(g.send_queue((agent.sysid, agent.compid), 3, queue_of(4)), 10)
    assert dropped and got == [3]
    assert a.held_version(GCS) == 3


async def test_forget_takes_the_same_version_again(make_endpoints):
    """A held version is ACKed, not delivered again; after forget() it is a new transfer
    (a restarted GCS reusing version 1 after the companion dropped its queue)."""
    gcs, (agent,), _ = await make_endpoints()
    await introduce(gcs, agent)
    g, a = ListTransfers(gcs), ListTransfers(agent)
    got: list = []
    a.on_queue(lambda p, v, e: got.append((v, [x.id for x in e])))
    peer = (agent.sysid, agent.compid)
    await asyncio.wait_for(g.send_queue(peer, 1, queue_of(2)), 10)
    await asyncio.wait_for(g.send_queue(peer, 1, queue_of(3)), 10)
    assert got == [(1, ["task_0", "task_1"])]
    a.forget(GCS)
    assert a.held_version(GCS) is None
    await asyncio.wait_for(g.send_queue(peer, 1, queue_of(3)), 10)
    assert got[-1] == (1, ["task_0", "task_1", "task_2"]) and a.held_version(GCS) == 1
    a.forget(GCS)  # forgetting twice, or what was never held, is harmless
    a.forget((200, 1))


async def test_newer_queue_replaces_half_sent_one(make_endpoints):
    gcs, (agent,), _ = await make_endpoints()
    await introduce(gcs, agent)
    g, a = ListTransfers(gcs), ListTransfers(agent)
    got = []
    second = asyncio.Event()
    a.on_queue(lambda p, v, e: (got.append((v, e)), second.set() if v == 2 else None))
    peer = (agent.sysid, agent.compid)
    old, new = [big_inspection(400, seed=1)], queue_of(5)
    # Let the first queue get half-way: items after the first 20 requested are never served.
    served = 0
    real_send = gcs.send

    def send(msg, p=None):
        nonlocal served
        if msg.get_type().startswith("ACW_LIST_") and getattr(msg, "version", None) == 1 and hasattr(msg, "seq"):
            served += 1
            if served > 20:
                return
        real_send(msg, p)

    gcs.send = send  # type: ignore[method-assign]
    first = asyncio.ensure_future(g.send_queue(peer, 1, old))
    while served <= 20:
        await gcs.wait_for("ACW_LIST_REQUEST", timeout=5)
    await asyncio.wait_for(g.send_queue(peer, 2, new), 10)
    await asyncio.wait_for(second.wait(), 5)
    with pytest.raises(Superseded):
        await first
    assert got == [(2, new)]  # nothing of version 1 was ever delivered
    assert a.held_version(GCS) == 2


async def test_stale_count_after_newer_changes_nothing(make_endpoints):
    """A delayed COUNT of an old version: the receiver asks, the sender says NOT_SERVING."""
    gcs, (agent,), _ = await make_endpoints()
    await introduce(gcs, agent)
    g, a = ListTransfers(gcs), ListTransfers(agent)
    got = []
    a.on_queue(lambda p, v, e: got.append(v))
    peer = (agent.sysid, agent.compid)
    await asyncio.wait_for(g.send_queue(peer, 5, queue_of(3)), 10)
    not_serving = agent.expect("ACW_LIST_ACK", lambda m: m.version == 4)
    gcs.send(mavlink.MAVLink_acw_list_count_message(peer[0], peer[1], mavlink.ACW_LIST_KIND_QUEUE, 4, 3), peer)
    ack = await asyncio.wait_for(not_serving, 5)
    assert ack.result == mavlink.ACW_LIST_RESULT_NOT_SERVING
    assert got == [5] and a.held_version(GCS) == 5


async def test_invalid_list_is_refused(make_endpoints):
    gcs, (agent,), _ = await make_endpoints()
    await introduce(gcs, agent)
    g, a = ListTransfers(gcs), ListTransfers(agent)
    got = []
    a.on_queue(lambda p, v, e: got.append(v))
    items = codec.entries_to_items(queue_of(2))
    items[0], items[1] = items[1], items[0]  # a waypoint item where an entry must be
    for i, it in enumerate(items):
        it.seq = i
    from acw.link import TransferFailed

    with pytest.raises(TransferFailed) as e:
        await asyncio.wait_for(g.send_items((agent.sysid, agent.compid), mavlink.ACW_LIST_KIND_QUEUE, 9, items), 10)
    assert e.value.result == mavlink.ACW_LIST_RESULT_INVALID and got == []


async def test_silent_receiver_raises_peer_lost(make_endpoints):
    from acw.link import PeerLost

    gcs, (agent,), _ = await make_endpoints()
    await introduce(gcs, agent)
    g = ListTransfers(gcs)  # the agent runs no ListTransfers: it never answers
    with pytest.raises(PeerLost):
        await asyncio.wait_for(g.send_queue((agent.sysid, agent.compid), 1, queue_of(2)), 10)


@pytest.mark.parametrize("loss", [0.0, 0.3])
async def test_task_intake_tool_to_gcs(make_endpoints, loss):
    gcs, (tool,), _ = await make_endpoints(loss_up=loss, loss_down=loss, timings=timings_for(loss))
    beacons(gcs, [tool])
    g, t = ListTransfers(gcs), ListTransfers(tool)
    got = []
    g.on_intake(lambda p, rid, task: got.append((p, rid, task)))
    task = big_inspection(120).task
    rid = await asyncio.wait_for(t.send_intake(GCS, task), 30)
    assert got == [((tool.sysid, tool.compid), rid, task)]


async def test_parallel_queues_to_five_agents_on_one_port(make_endpoints):
    gcs, agents, _ = await make_endpoints(agents=5, loss_up=0.3, loss_down=0.3, seed=5)
    beacons(gcs, agents)
    for a in agents:
        await introduce(gcs, a)
    g = ListTransfers(gcs)
    got: dict[int, list] = {}
    for a in agents:
        ListTransfers(a).on_queue(lambda p, v, e, a=a: got.__setitem__(a.sysid, e))
    queues = {a.sysid: queue_of(8, seed=a.sysid) for a in agents}
    await asyncio.wait_for(asyncio.gather(*(g.send_queue((a.sysid, a.compid), 1, queues[a.sysid]) for a in agents)), 30)
    assert got == queues  # each agent got its own queue, none a neighbour's
