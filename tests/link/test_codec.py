"""Codec: every message and every domain object survives the wire exactly."""

from __future__ import annotations

import random
import struct

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acw.dialect import MESSAGE_IDS, mavlink
from acw.link import codec
from acw.link.signing import Signer
from acw.tasks import Assignment, Task, TaskType


def wire(msg, key: bytes | None = bytes(32)):
    """Pack `msg` (signed when key) and parse it back with a fresh parser."""
    tx = mavlink.MAVLink(None, srcSystem=7, srcComponent=191)
    if key:
        s = Signer(key)
        s.setup(tx, 3)
        s.stamp(tx)
    buf = msg.pack(tx)
    rx = mavlink.MAVLink(None)
    out = rx.parse_buffer(buf)
    assert out and len(out) == 1, out
    return out[0]


def random_value(ftype: str, n: int, rng: random.Random, name: str):
    def one():
        if ftype == "float":
            return struct.unpack("<f", struct.pack("<f", rng.uniform(-1e4, 1e4)))[0]
        if ftype == "double":
            return rng.uniform(-1e6, 1e6)
        bits = int("".join(c for c in ftype if c.isdigit()) or 8)
        if ftype.startswith("int"):
            return rng.randrange(-(2 ** (bits - 1)), 2 ** (bits - 1))
        return rng.randrange(2 ** bits)

    if ftype == "char":
        # UTF-8 text filling the field, without cutting a character.
        alphabet = "abcXYZ_-.0123456789äöü€ "
        out = ""
        while True:
            c = rng.choice(alphabet)
            if len((out + c).encode()) > n:
                return out.rstrip(" ") or "x"
            out += c
    if n:
        return [one() for _ in range(n)]
    return one()


@pytest.mark.parametrize("name", sorted(MESSAGE_IDS))
@pytest.mark.parametrize("seed", [1, 2])
def test_every_message_round_trips(name, seed):
    rng = random.Random(f"{name}{seed}")
    cls = codec.message_class(name)
    lengths = codec._field_lengths(cls)
    values = {f: random_value(cls.fieldtypes[i], lengths[f], rng, f) for i, f in enumerate(cls.fieldnames)}
    msg = codec.make(name, **values)
    back = wire(msg)
    assert back.get_type() == name
    assert codec.fields(back) == values


def test_make_defaults_and_refusals():
    m = codec.make("ACW_TASK_RESULT", task_id="t1")
    assert codec.fields(wire(m)) == {"target_system": 0, "target_component": 0, "ack_seq": 0, "task_id": "t1",
                                         "queue_version": 0, "outcome": 0, "cause": ""}
    with pytest.raises(codec.CodecError):
        codec.make("ACW_TASK_RESULT", task_id="x" * 25)  # ids are never cut
    with pytest.raises(codec.CodecError):
        codec.make("ACW_TASK_RESULT", nonsense=1)
    reason = "é" * 150  # 300 bytes: free text is cut at a character boundary
    m = wire(codec.make("ACW_INTAKE_RESULT", reason=reason))
    assert codec.text(m, "reason") == "é" * 100


coord = st.floats(allow_nan=False, allow_infinity=False, width=64)
ident = st.text(st.characters(min_codepoint=33, max_codepoint=0x2FF, blacklist_characters="\n"), min_size=1,
                max_size=8)
waypoints = st.lists(st.tuples(coord, coord, coord), max_size=35).map(tuple)


@st.composite
def assignments(draw):
    ttype = draw(st.sampled_from(list(TaskType)))
    task = Task(draw(ident), ttype, waypoints=draw(waypoints), human=draw(st.one_of(st.just(""), ident)),
                distance=draw(coord), number=draw(st.integers(-2**31, 2**31 - 1)), tool=draw(st.one_of(st.just(""), ident)),
                pad=draw(st.one_of(st.just(""), ident)), target_level=draw(coord))
    return Assignment(task, agents=tuple(draw(st.lists(ident, max_size=30))), waypoints=draw(waypoints),
                      formation=draw(st.sampled_from(["", "line", "pair", "triangle", "square", "circle"])),
                      slot=draw(st.integers(0, 65535)))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(assignments(), max_size=4))
def test_queues_round_trip_exactly(entries):
    items = [wire(it) for it in codec.entries_to_items(entries)]
    assert codec.items_to_entries(items) == entries


def test_500_waypoints_and_many_agents():
    rng = random.Random(5)
    wps = tuple((rng.uniform(-1e3, 1e3), rng.uniform(-1e3, 1e3), rng.uniform(0, 100)) for _ in range(500))
    a = Assignment(Task("big", TaskType.INSPECT, waypoints=wps), agents=tuple(f"uav_{i:020d}" for i in range(40)),
                   waypoints=wps[100:300])
    items = codec.entries_to_items([a])
    assert len(items) == 1 + 50 + 20 + 5  # entry, task wps, assigned wps, agent ids (24-byte ids, 8 per item)
    assert codec.items_to_entries([wire(i) for i in items]) == [a]


def test_intake_task_round_trip():
    t = Task("tâche", TaskType.MONITOR, human="human_target_1", distance=1.7, number=3)
    items = codec.task_to_items(t)
    assert all(i.list_kind == mavlink.ACW_LIST_KIND_INTAKE for i in items)
    assert codec.items_to_task([wire(i) for i in items]) == t


def test_inconsistent_items_are_refused():
    a = Assignment(Task("t", TaskType.INSPECT, waypoints=((1.0, 2.0, 3.0),) * 15), agents=("a", "b"))
    items = codec.entries_to_items([a, a])
    for broken in (items[1:], items[:1] + items[2:], items[:-1] + items[:1], [items[0], items[2], items[1]] + items[3:]):
        with pytest.raises(codec.CodecError):
            codec.items_to_entries(broken)
    with pytest.raises(codec.CodecError):
        codec.items_to_task(items)  # two entries are not an intake
    with pytest.raises(codec.CodecError):
        codec.entries_to_items([Assignment(Task("t", TaskType.MONITOR), agents=("bad\nid",))])


@pytest.mark.parametrize("n", [0, 1, 5, 799, 800, 801, 2000])
def test_bt_states_pack_two_bits_per_node(n):
    rng = random.Random(n)
    states = [rng.randrange(4) for _ in range(n)]
    msgs = [wire(m) for m in codec.pack_bt_states(states, codec.tree_hash("MainTree\nSequence"), 123)]
    assert len(msgs) == max(1, -(-n // 800))
    out: list[int] | None = None
    for m in reversed(msgs):  # parts may arrive in any order
        out = codec.unpack_bt_states(m, out)
    assert out == states
    assert all(m.tree_hash == codec.tree_hash("MainTree\nSequence") for m in msgs)


@pytest.mark.parametrize("doc", ["", "x", "€" * 500, '{"agents": [' + ", ".join(['"uav"'] * 300) + "]}"])
def test_long_text_in_parts(doc):
    parts = codec.split_text(doc)
    assert all(len(p) <= 200 for p in parts)
    msgs = [wire(codec.make("ACW_QUERY_REPLY", request_id=1, part=i, parts=len(parts), text=p)) for i, p in enumerate(parts)]
    assert codec.join_text(list(reversed(msgs))) == doc


def test_enum_conversions():
    from acw.tasks import AcwType

    for t in AcwType:
        assert codec.acw_type_from_wire(codec.acw_type_to_wire(t)) is t
    assert codec.acw_type_from_wire(mavlink.ACW_TYPE_UNKNOWN) is None


@pytest.mark.parametrize("state", ["ok", "lost", "telemetry_frozen", "failed"])
def test_beacon_autopilot_link_round_trips(state):
    msg = codec.make("ACW_AGENT_BEACON", agent_id="uav_1", acw_type=mavlink.ACW_TYPE_SAFETY, session=7,
                     time_usec=123, autopilot_link=codec.autopilot_link_to_wire(state))
    back = wire(msg)
    assert codec.autopilot_link_from_wire(back.autopilot_link) == state
    assert (codec.text(back, "agent_id"), back.session, back.time_usec) == ("uav_1", 7, 123)


def test_beacon_autopilot_link_is_a_backward_compatible_extension():
    """An older companion's beacon (no extension byte) still validates and reads "ok"; an
    unknown value reads "failed"; an unknown word is refused."""
    from pymavlink.generator.mavcrc import x25crc

    cls = codec.message_class("ACW_AGENT_BEACON")
    assert cls.ordered_fieldnames[-1] == "autopilot_link"  # extensions travel last, after the base fields
    crc = x25crc()
    crc.accumulate_str("ACW_AGENT_BEACON ")
    types = dict(zip(cls.fieldnames, cls.fieldtypes))
    for name, n in zip(cls.ordered_fieldnames[:-1], cls.array_lengths):
        crc.accumulate_str(f"{types[name]} {name} ")
        if n:
            crc.accumulate([n])
    assert cls.crc_extra == (crc.crc & 0xFF) ^ (crc.crc >> 8)  # the extension does not change it
    tx = mavlink.MAVLink(None, srcSystem=3, srcComponent=191)
    full = "x" * 24  # the base layout's last field, filled: MAVLink 2 cuts only trailing zeros
    old = codec.make("ACW_AGENT_BEACON", agent_id="uav_3", current_task=full, autopilot_link=0).pack(tx)
    formats = cls.native_format.decode()[1:]  # one struct code per ordered field, after "<"
    base = sum(struct.calcsize(f"<{c}") * max(1, n) for c, n in zip(formats[:-1], cls.array_lengths[:-1]))
    assert old[1] == base  # the payload of the old layout: no extension byte
    new = codec.make("ACW_AGENT_BEACON", agent_id="uav_3", current_task=full, autopilot_link=2).pack(tx)
    assert new[1] == base + 1
    back = mavlink.MAVLink(None).parse_buffer(old)[0]
    assert codec.autopilot_link_from_wire(back.autopilot_link) == "ok"
    assert codec.autopilot_link_from_wire(200) == "failed"
    with pytest.raises(codec.CodecError, match="unknown autopilot link state"):
        codec.autopilot_link_to_wire("meh")


def test_random_item_sequences_decode_or_raise_codec_error():
    """Whatever items arrive, decoding gives entries or a CodecError, never anything else."""
    for seed in range(300):
        check_random_items(random.Random(seed))


def check_random_items(rng: random.Random) -> None:
    items = []
    for _ in range(rng.randint(1, 6)):
        name = rng.choice(["ACW_LIST_ENTRY", "ACW_LIST_WAYPOINTS", "ACW_LIST_AGENTS"])
        cls = codec.message_class(name)
        lengths = codec._field_lengths(cls)
        values = {f: random_value(cls.fieldtypes[i], lengths[f], rng, f) for i, f in enumerate(cls.fieldnames)}
        if rng.random() < 0.7:  # often plausible small numbers, to get past the first checks
            for f in ("entry", "first", "task_wp_count", "assigned_wp_count", "agent_count", "wp_set"):
                if f in values:
                    values[f] = rng.randrange(3)
            if "n" in values:
                values["n"] = rng.randrange(12)
            if "task_type" in values:
                values["task_type"] = rng.randrange(6)
        items.append(wire(codec.make(name, **values)))
    try:
        codec.items_to_entries(items)
    except codec.CodecError:
        pass
