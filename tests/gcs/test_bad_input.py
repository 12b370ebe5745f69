"""Bad input: every invalid task form through the real CLI gets its reason; fields a
type does not take and garbled strings at the wire level are refused; 10,000 random,
mutated and forged frames at the GCS port change nothing and crash nothing."""

from __future__ import annotations

import asyncio
import random
import socket

import pytest

from acw.dialect import ID_RANGE, mavlink
from acw.link import codec
from acw.link.endpoint import GCS_COMPID, GCS_SYSID
from acw.link.keys import generate_key, load_key
from acw.tasks import Assignment, IntakeResult, Task, TaskType
from console.client import GcsClient, NoAnswer
from tests.gcs.scripted import GcsProcess, ScriptedCompanion, cli

SPEEDUP = 10.0
GCS = (GCS_SYSID, GCS_COMPID)

# (CLI arguments after `acw task add`, a fragment of the reason the GCS must give)
INVALID_FORMS = [
    (["deliver", "--id", "bad_1", "--tool", "spanner", "--human", "human_target_1"], "unknown tool 'spanner'"),
    (["deliver", "--id", "bad_2", "--tool", "hammer", "--human", "nobody"], "unknown human 'nobody'"),
    (["monitor", "--id", "bad_3", "--human", "human_target_1", "--distance", "1.5", "--number", "0"],
     "at least 1"),
    (["monitor", "--id", "bad_4", "--human", "human_target_1", "--distance", "1.5", "--number", "99"],
     "above the maximum"),
    (["monitor", "--id", "bad_5", "--human", "human_target_1", "--distance", "0", "--number", "2"], "must be > 0"),
    (["monitor", "--id", "bad_6", "--human", "human_target_1", "--distance", "-1", "--number", "2"], "must be > 0"),
    (["monitor", "--id", "bad_7", "--human", "human_target_1", "--distance", "nan", "--number", "2"], "finite"),
    (["inspect", "--id", "bad_8"], "at least one waypoint"),
    (["inspect", "--id", "bad_9", "--wp", "500,0,2"], "outside the world's bounds"),
    (["inspect", "--id", "bad_10", "--wp", "nan,0,2"], "finite"),
    (["inspect", "--id", "bad_11", "--wp", "0,inf,2"], "finite"),
    (["inspect", "--id", "x" * 25, "--wp", "0,0,2"], "25 bytes"),
    (["inspect", "--id", "", "--wp", "0,0,2"], "non-empty"),
    (["monitor", "--id", "bad_12", "--human", "h" * 30, "--distance", "1", "--number", "1"], "30 bytes"),
]


@pytest.fixture
async def running(tmp_path, fleet, key_file, gcs_planner):
    gcs = GcsProcess(tmp_path, fleet.gcs_port, key_file=key_file, speedup=SPEEDUP, planner_config=gcs_planner).start()
    comp = None
    try:
        await gcs.wait_event("listening")
        rc, out, err = await cli("task", "add", "deliver", "--id", "task_1", "--tool", "hammer", "--human",
                                 "human_target_2", port=fleet.gcs_port, key_file=key_file)
        assert rc == 0, err
        comp = await ScriptedCompanion(fleet.by_id("uav_1"), fleet.gcs_port, load_key(key_file), SPEEDUP).start()
        await comp.wait_queue(["task_1"])
        yield gcs, comp
    finally:
        if comp:
            await comp.stop()
        gcs.stop()


def _tasks_and_queues(status: dict) -> tuple:
    return ([(t["id"], t["type"], t["state"], t["agents"], t["params"]) for t in status["tasks"]],
            {a["id"]: a["queue"] for a in status["agents"]})


async def test_invalid_forms_through_the_cli(running, fleet, key_file):
    gcs, comp = running
    received = len(comp.received)
    results = await asyncio.gather(*(cli("task", "add", *args, port=fleet.gcs_port, key_file=key_file)
                                     for args, _ in INVALID_FORMS))
    for (args, reason), (rc, out, err) in zip(INVALID_FORMS, results):
        assert rc == 1, (args, rc, out, err)
        assert reason in err, (args, err)
    # Not a task at all, or a cancel of nothing: refused with the reason too.
    rc, out, err = await cli("task", "cancel", "no_such_task", port=fleet.gcs_port, key_file=key_file)
    assert rc == 1 and "no unfinished task" in err
    rc, out, err = await cli("human", "move", "nobody", "1", "2", "3", port=fleet.gcs_port, key_file=key_file)
    assert rc == 1 and "unknown human" in err
    rc, out, err = await cli("human", "move", "human_target_1", "1", "2", "900", port=fleet.gcs_port, key_file=key_file)
    assert rc == 1 and "outside" in err
    rc, out, err = await cli("permit", "uav_9", port=fleet.gcs_port, key_file=key_file)
    assert rc == 1 and "not connected" in err
    rc, out, err = await cli("task", "add", "fly", "--id", "x", port=fleet.gcs_port, key_file=key_file)
    assert rc == 2 and "invalid choice" in err
    # Nothing already planned changed.
    async with GcsClient("127.0.0.1", fleet.gcs_port, key=load_key(key_file)) as c:
        st = await c.status()
    assert [t["id"] for t in st["tasks"]] == ["task_1"]
    assert len(comp.received) == received and comp.ids == ["task_1"]
    assert not [e for e in gcs.events() if e["event"] == "plan" and e["reasons"] != ["agent_connected"]
                and e["seq"] > 3 and e["changed"]]


async def _raw_intake(c: GcsClient, task: Task, patch=None) -> object:
    """An intake built item by item, optionally patched after encoding (wire-level forms)."""
    items = codec.entries_to_items([Assignment(task)], mavlink.ACW_LIST_KIND_INTAKE)
    if patch:
        patch(items)
    rid = c.ep.acks.next_seq()
    fut = c.ep.expect("ACW_INTAKE_RESULT", lambda m: m.request_id == rid)
    sender = asyncio.ensure_future(c.lists.send_items(GCS, mavlink.ACW_LIST_KIND_INTAKE, rid, items))
    try:
        return await asyncio.wait_for(fut, 5)
    finally:
        sender.cancel()


async def test_wire_level_fields_and_strings(running, fleet, key_file):
    gcs, comp = running
    async with GcsClient("127.0.0.1", fleet.gcs_port, key=load_key(key_file)) as c:
        # A deliver carrying a monitoring distance: a field its type does not take.
        m = await _raw_intake(c, Task("w_1", TaskType.DELIVER, tool="hammer", human="human_target_1", distance=3.0))
        assert m.result == IntakeResult.REJECTED and "does not take parameter 'distance'" in codec.text(m, "reason")
        m = await _raw_intake(c, Task("w_2", TaskType.MONITOR, human="human_target_1", distance=1, number=1,
                                      waypoints=((0, 0, 1),)))
        assert m.result == IntakeResult.REJECTED and "waypoints" in codec.text(m, "reason")
        # Planner-only task type.
        m = await _raw_intake(c, Task("w_3", TaskType.RECHARGE, pad="charging_station_1", target_level=1.0))
        assert m.result == IntakeResult.REJECTED and "planner only" in codec.text(m, "reason")

        # An id of 24 bytes that is not UTF-8.
        def garble(items):
            items[0].task_id = items[0]._task_id_raw = b"\xff\xfe" + b"a" * 22

        m = await _raw_intake(c, Task("w_4", TaskType.INSPECT, waypoints=((0, 0, 2),)), garble)
        assert m.result == IntakeResult.REJECTED and "UTF-8" in codec.text(m, "reason")
        st = await c.status()
    assert [t["id"] for t in st["tasks"]] == ["task_1"]


def _random_message(rng: random.Random) -> object:
    """Any message of our dialect with random field values."""
    cls = mavlink.mavlink_map[rng.choice(sorted(ID_RANGE & mavlink.mavlink_map.keys()))]
    args = []
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))
    for name, ftype in zip(cls.fieldnames, cls.fieldtypes):
        n = lengths[name]
        if ftype == "char":
            args.append(bytes(rng.randrange(256) for _ in range(rng.randrange(n + 1))))
            continue
        def one(ftype: str = ftype):
            if ftype in ("float", "double"):
                return rng.choice([rng.uniform(-1e6, 1e6), float("nan"), float("inf"), 0.0])
            bits = int("".join(ch for ch in ftype if ch.isdigit()) or 8)
            if ftype.startswith("u"):
                return rng.randrange(2 ** bits)
            return rng.randrange(-(2 ** (bits - 1)), 2 ** (bits - 1))
        args.append([one() for _ in range(n)] if n else one())
    return cls(*args)


async def test_ten_thousand_bad_frames_change_nothing(running, fleet, key_file, tmp_path):
    gcs, comp = running
    key = load_key(key_file)
    async with GcsClient("127.0.0.1", fleet.gcs_port, key=key) as c:
        before = _tasks_and_queues(await c.status())
    received = len(comp.received)
    rng = random.Random(6)
    # Real signed frames to mutate (captured from a legitimate tool's packer).
    good = mavlink.MAVLink(None, srcSystem=250, srcComponent=201)
    good.signing.secret_key, good.signing.sign_outgoing, good.signing.link_id = key, True, 1
    good.signing.timestamp = 1
    captured = [bytes(_random_message(rng).pack(good)) for _ in range(50)]
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    forger = mavlink.MAVLink(None)
    try:
        for i in range(10_000):
            kind = i % 4
            if kind == 0:  # noise
                data = bytes(rng.randrange(256) for _ in range(rng.randrange(1, 280)))
            elif kind == 1:  # a real frame with bytes flipped
                b = bytearray(rng.choice(captured))
                for _ in range(rng.randrange(1, 4)):
                    b[rng.randrange(len(b))] = rng.randrange(256)
                data = bytes(b)
            elif kind == 2:  # a well-formed but unsigned acw message from anyone
                forger.srcSystem, forger.srcComponent = rng.randrange(256), rng.randrange(256)
                data = bytes(_random_message(rng).pack(forger))
            else:  # a replayed signed frame (timestamp far in the past)
                data = rng.choice(captured)
            sock.sendto(data, ("127.0.0.1", fleet.gcs_port))
            if i % 200 == 0:
                await asyncio.sleep(0.005)  # let the companion keep beaconing
    finally:
        sock.close()

    # Forged intakes: unsigned, and signed with another key. Neither is answered.
    other = load_key(generate_key(tmp_path / "other.key"))
    for k in (None, other):
        async with GcsClient("127.0.0.1", fleet.gcs_port, key=k, timeout=1.0) as bad:
            with pytest.raises(NoAnswer):
                await bad.add_task({"id": "forged", "type": "deliver", "tool": "hammer", "human": "human_target_1"})
            with pytest.raises(NoAnswer):
                await bad.mission_over()

    assert gcs.proc.poll() is None, gcs.output()
    async with GcsClient("127.0.0.1", fleet.gcs_port, key=key) as c:
        st = await c.status()
    assert _tasks_and_queues(st) == before
    link = st["link"]
    assert link["unsigned"] > 2000 and link["bad_frames"] + link["bad_signature"] + link["replayed"] > 1000
    assert link["internal_errors"] == 0
    assert len(comp.received) == received and comp.ids == ["task_1"]
    assert not st["gcs"]["mission_over"]
