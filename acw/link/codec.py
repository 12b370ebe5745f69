"""Domain objects ⇄ acw MAVLink messages, the one place both sides agree on the encoding.

- `make(name, **fields)` builds any message of the dialect: strings are given as `str`
  (encoded UTF-8, refused if too long rather than silently cut), missing fields are zero.
- `text(msg, field)` / `fields(msg)` read char fields back as UTF-8 (pymavlink would decode
  them as ASCII and mangle non-ASCII ids).
- `entries_to_items` / `items_to_entries` turn a task queue (`Assignment`s) or one intake
  `Task` into the item messages of a list transfer and back, exactly (floats travel as
  doubles, ids as UTF-8).
- `pack_bt_states` / `unpack_bt_states`: behaviour-tree node states, 2 bits a node.
- `split_text` / `join_text`: long UTF-8 documents (query replies) in 200-byte parts.
- `pack_traffic` / `unpack_traffic`: other vehicles' positions, set-points and move states
  (separation), with the echo of the recipient's own last set-point.
- Enum conversions between acw.tasks and the dialect, and the agent beacon's
  `autopilot_link` (a MAVLink 2 extension) ⇄ the status document's words (acw.status).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Iterable, Sequence
from typing import Any, NamedTuple

from acw.dialect import mavlink
from acw.separation import MoveState
from acw.status import AUTOPILOT_LINK_OK
from acw.tasks import AcwType, Assignment, IntakeResult, Task, TaskOutcome, TaskType

Message = Any  # a pymavlink MAVLink_message of the acw dialect


class CodecError(ValueError):
    """A value does not fit its field, or received items do not make a valid list."""


# ---------------------------------------------------------------- enums

ACW_TYPE_TO_WIRE = {AcwType.PHYSICAL: mavlink.ACW_TYPE_PHYSICAL, AcwType.INSPECTION: mavlink.ACW_TYPE_INSPECTION,
                    AcwType.SAFETY: mavlink.ACW_TYPE_SAFETY}
ACW_TYPE_FROM_WIRE = {v: k for k, v in ACW_TYPE_TO_WIRE.items()}
TASK_TYPE_TO_WIRE = {TaskType.INSPECT: mavlink.ACW_TASK_TYPE_INSPECT, TaskType.MONITOR: mavlink.ACW_TASK_TYPE_MONITOR,
                     TaskType.DELIVER: mavlink.ACW_TASK_TYPE_DELIVER, TaskType.RECHARGE: mavlink.ACW_TASK_TYPE_RECHARGE}
TASK_TYPE_FROM_WIRE = {v: k for k, v in TASK_TYPE_TO_WIRE.items()}


def acw_type_to_wire(t: AcwType | None) -> int:
    return ACW_TYPE_TO_WIRE.get(t, mavlink.ACW_TYPE_UNKNOWN) if t is not None else mavlink.ACW_TYPE_UNKNOWN


def acw_type_from_wire(v: int) -> AcwType | None:
    """None for ACW_TYPE_UNKNOWN or a value this build does not know."""
    return ACW_TYPE_FROM_WIRE.get(v)


def outcome_from_wire(v: int) -> TaskOutcome:
    return TaskOutcome(v)  # same numbering as the dialect (checked in tests)


def intake_result_from_wire(v: int) -> IntakeResult:
    return IntakeResult(v)


AUTOPILOT_LINK_TO_WIRE = {AUTOPILOT_LINK_OK: mavlink.ACW_AUTOPILOT_LINK_OK, "lost": mavlink.ACW_AUTOPILOT_LINK_LOST,
                          "telemetry_frozen": mavlink.ACW_AUTOPILOT_LINK_TELEMETRY_FROZEN,
                          "failed": mavlink.ACW_AUTOPILOT_LINK_FAILED}
AUTOPILOT_LINK_FROM_WIRE = {v: k for k, v in AUTOPILOT_LINK_TO_WIRE.items()}


def autopilot_link_to_wire(state: str) -> int:
    """ACW_AGENT_BEACON.autopilot_link for an acw.status.AUTOPILOT_LINK_STATES word."""
    v = AUTOPILOT_LINK_TO_WIRE.get(state)
    if v is None:
        raise CodecError(f"unknown autopilot link state {state!r}")
    return v


def autopilot_link_from_wire(v: int) -> str:
    """The word for a beacon's autopilot_link. A beacon without the extension (an older
    companion) carries 0: "ok". A value this build does not know is "failed": whatever a newer
    companion means by it, the link is not the plain usable one."""
    return AUTOPILOT_LINK_FROM_WIRE.get(int(v), "failed")


# ---------------------------------------------------------------- generic messages


def message_class(name: str) -> type[Any]:
    """The generated class for e.g. "ACW_TASK_RESULT" (or any common.xml message)."""
    cls = getattr(mavlink, f"MAVLink_{name.lower()}_message", None)
    if cls is None:
        raise KeyError(f"no MAVLink message {name!r} in the acw dialect")
    return cls


_LENGTHS: dict[type[Any], dict[str, int]] = {}


def _field_lengths(cls: type[Any]) -> dict[str, int]:
    """Array length per field (0 for scalars), by field name."""
    got = _LENGTHS.get(cls)
    if got is None:
        by_ordered = dict(zip(cls.ordered_fieldnames, cls.array_lengths))
        got = _LENGTHS[cls] = {f: by_ordered[f] for f in cls.fieldnames}
    return got


def encode_text(value: str, size: int, what: str, *, truncate: bool = False) -> bytes:
    """UTF-8 bytes for a char[size] field; too long → CodecError, or cut at a character
    boundary when `truncate` (free text such as reasons)."""
    raw = value.encode("utf-8")
    if len(raw) <= size:
        return raw
    if not truncate:
        raise CodecError(f"{what} {value!r} is {len(raw)} bytes, the field holds {size}")
    return raw[:size].decode("utf-8", errors="ignore").encode("utf-8")


def make(name: str, **values: Any) -> Message:
    """Build message `name`; str values of char fields are UTF-8 encoded, missing fields zero.

    Free-text fields (reason, cause, text) are cut to fit; ids that do not fit raise CodecError.
    """
    cls = message_class(name)
    lengths = _field_lengths(cls)
    unknown = set(values) - set(cls.fieldnames)
    if unknown:
        raise CodecError(f"{name} has no field {sorted(unknown)[0]!r}")
    args: list[Any] = []
    for i, f in enumerate(cls.fieldnames):
        ftype = cls.fieldtypes[i]
        n = lengths[f]
        v = values.get(f)
        if ftype == "char":
            if v is None:
                v = b""
            elif isinstance(v, str):
                v = encode_text(v, n, f"{name}.{f}", truncate=f in _FREE_TEXT)
            elif len(v) > n:
                raise CodecError(f"{name}.{f} is {len(v)} bytes, the field holds {n}")
            args.append(bytes(v))
        elif n:
            seq = list(v) if v is not None else []
            if len(seq) > n:
                raise CodecError(f"{name}.{f} has {len(seq)} values, the field holds {n}")
            zero = 0.0 if ftype in ("float", "double") else 0
            args.append(seq + [zero] * (n - len(seq)))
        else:
            args.append(v if v is not None else (0.0 if ftype in ("float", "double") else 0))
    return cls(*args)


_FREE_TEXT = frozenset({"reason", "cause", "text", "arg"})


def text(msg: Message, field: str) -> str:
    """A char field decoded as UTF-8 (invalid bytes replaced)."""
    raw = getattr(msg, f"_{field}_raw", None)
    if raw is None:
        raw = getattr(msg, field)
    if isinstance(raw, str):
        return raw
    return bytes(raw).split(b"\x00", 1)[0].decode("utf-8", errors="replace")


def fields(msg: Message) -> dict[str, Any]:
    """All fields of `msg` by name, char fields as UTF-8 str."""
    out: dict[str, Any] = {}
    for i, f in enumerate(msg.fieldnames):
        out[f] = text(msg, f) if msg.fieldtypes[i] == "char" else getattr(msg, f)
    return out


# ---------------------------------------------------------------- list items (queue, intake)

WAYPOINTS_PER_ITEM = 10  # ACW_LIST_WAYPOINTS.xyz is double[30]
NAMES_BYTES = 200  # ACW_LIST_AGENTS.names is char[200]
MAX_ITEMS = 65535  # item index is uint16


def _id(value: str, what: str) -> bytes:
    return encode_text(value, 24, what)


def entries_to_items(entries: Sequence[Assignment], list_kind: int = mavlink.ACW_LIST_KIND_QUEUE) -> list[Message]:
    """The items of a list transfer for `entries`, in order: per entry an ACW_LIST_ENTRY, its
    task waypoints, its assigned waypoints, its agent ids. version/target are left 0 for the
    transfer to fill in; seq is the item index."""
    items: list[Message] = []
    for e_index, a in enumerate(entries):
        t = a.task
        if t.type not in TASK_TYPE_TO_WIRE:
            raise CodecError(f"task {t.id!r} has unknown type {t.type!r}")
        for agent in a.agents:
            if "\n" in agent or not agent:
                raise CodecError(f"agent id {agent!r} is empty or contains a newline")
            _id(agent, "agent id")
        if len(a.agents) > 255:
            raise CodecError(f"task {t.id!r} lists {len(a.agents)} agents, at most 255 travel")
        for wps in (t.waypoints, a.waypoints):
            if len(wps) > 65535:
                raise CodecError(f"task {t.id!r} has {len(wps)} waypoints, at most 65535 travel")
        if not -2**31 <= t.number < 2**31:
            raise CodecError(f"task {t.id!r}: number {t.number} does not fit in int32")
        if not 0 <= a.slot <= 65535:
            raise CodecError(f"task {t.id!r}: slot {a.slot} does not fit in uint16")
        items.append(make(
            "ACW_LIST_ENTRY", list_kind=list_kind, seq=len(items), entry=e_index,
            task_id=_id(t.id, "task id"), task_type=TASK_TYPE_TO_WIRE[t.type],
            human=_id(t.human, "human id"), tool=_id(t.tool, "tool id"), pad=_id(t.pad, "pad id"),
            distance=float(t.distance), number=int(t.number), target_level=float(t.target_level),
            formation=encode_text(a.formation, 16, "formation"), slot=a.slot,
            task_wp_count=len(t.waypoints), assigned_wp_count=len(a.waypoints), agent_count=len(a.agents),
        ))
        for wp_set, wps in ((mavlink.ACW_WP_SET_TASK, t.waypoints), (mavlink.ACW_WP_SET_ASSIGNED, a.waypoints)):
            for first in range(0, len(wps), WAYPOINTS_PER_ITEM):
                chunk = wps[first:first + WAYPOINTS_PER_ITEM]
                xyz = [float(c) for w in chunk for c in w]
                if len(xyz) != 3 * len(chunk):
                    raise CodecError(f"task {t.id!r}: a waypoint is not (x, y, z)")
                items.append(make("ACW_LIST_WAYPOINTS", list_kind=list_kind, seq=len(items), wp_set=wp_set,
                                  first=first, n=len(chunk), xyz=xyz))
        for first, names in _name_chunks(a.agents):
            items.append(make("ACW_LIST_AGENTS", list_kind=list_kind, seq=len(items), first=first, n=len(names),
                              names="\n".join(names).encode()))
    if len(items) > MAX_ITEMS:
        raise CodecError(f"the list needs {len(items)} items, at most {MAX_ITEMS} travel")
    return items


def _name_chunks(names: Sequence[str]) -> Iterable[tuple[int, list[str]]]:
    chunk: list[str] = []
    size = 0
    first = 0
    for i, n in enumerate(names):
        b = len(n.encode()) + (1 if chunk else 0)
        if chunk and size + b > NAMES_BYTES:
            yield first, chunk
            chunk, size, first = [], 0, i
            b = len(n.encode())
        chunk.append(n)
        size += b
    if chunk:
        yield first, chunk


def items_to_entries(items: Sequence[Message]) -> list[Assignment]:
    """Rebuild the entries from a complete, ordered list of items; CodecError if inconsistent."""
    out: list[Assignment] = []
    i = 0
    while i < len(items):
        head = items[i]
        if head.get_type() != "ACW_LIST_ENTRY":
            raise CodecError(f"item {i} is {head.get_type()}, expected ACW_LIST_ENTRY")
        if head.entry != len(out):
            raise CodecError(f"item {i} is entry {head.entry}, expected {len(out)}")
        ttype = TASK_TYPE_FROM_WIRE.get(head.task_type)
        if ttype is None:
            raise CodecError(f"entry {head.entry} has unknown task type {head.task_type}")
        i += 1
        sets: dict[int, list[tuple[float, float, float]]] = {mavlink.ACW_WP_SET_TASK: [], mavlink.ACW_WP_SET_ASSIGNED: []}
        want = {mavlink.ACW_WP_SET_TASK: head.task_wp_count, mavlink.ACW_WP_SET_ASSIGNED: head.assigned_wp_count}
        agents: list[str] = []
        while i < len(items) and items[i].get_type() != "ACW_LIST_ENTRY":
            it = items[i]
            if it.get_type() == "ACW_LIST_WAYPOINTS":
                dest = sets.get(it.wp_set)
                if dest is None or it.first != len(dest) or not 1 <= it.n <= WAYPOINTS_PER_ITEM:
                    raise CodecError(f"item {i}: waypoints out of order")
                xyz = it.xyz
                dest.extend((xyz[3 * k], xyz[3 * k + 1], xyz[3 * k + 2]) for k in range(it.n))
            elif it.get_type() == "ACW_LIST_AGENTS":
                names = text(it, "names").split("\n")
                if it.first != len(agents) or len(names) != it.n:
                    raise CodecError(f"item {i}: agent ids out of order")
                agents.extend(names)
            else:
                raise CodecError(f"item {i} is {it.get_type()}, not a list item")
            i += 1
        for wp_set, got in sets.items():
            if len(got) != want[wp_set]:
                raise CodecError(f"entry {head.entry}: {len(got)} waypoints of set {wp_set}, announced {want[wp_set]}")
        if len(agents) != head.agent_count:
            raise CodecError(f"entry {head.entry}: {len(agents)} agent ids, announced {head.agent_count}")
        task = Task(
            id=text(head, "task_id"), type=ttype, waypoints=tuple(sets[mavlink.ACW_WP_SET_TASK]),
            human=text(head, "human"), distance=head.distance, number=head.number, tool=text(head, "tool"),
            pad=text(head, "pad"), target_level=head.target_level,
        )
        out.append(Assignment(task=task, agents=tuple(agents), waypoints=tuple(sets[mavlink.ACW_WP_SET_ASSIGNED]),
                              formation=text(head, "formation"), slot=head.slot))
    return out


def task_to_items(task: Task) -> list[Message]:
    """The items of a task intake (list kind INTAKE): one entry, no planner decisions."""
    return entries_to_items([Assignment(task=task)], mavlink.ACW_LIST_KIND_INTAKE)


def items_to_task(items: Sequence[Message]) -> Task:
    entries = items_to_entries(items)
    if len(entries) != 1:
        raise CodecError(f"an intake carries exactly one task, got {len(entries)}")
    return entries[0].task


# ---------------------------------------------------------------- behaviour-tree status

BT_NODES_PER_MESSAGE = 800  # states is uint8[200], 4 nodes a byte


def tree_hash(structure: str) -> int:
    """A 32-bit hash of a tree's structure (e.g. its node names and types, depth-first, one per
    line), so the GCS knows which tree the node indices refer to."""
    return zlib.crc32(structure.encode("utf-8")) & 0xFFFFFFFF


def pack_bt_states(states: Sequence[int], tree: int, time_usec: int = 0) -> list[Message]:
    """ACW_BT_STATUS messages (one per 800 nodes) for node states 0..3 (ACW_BT_NODE_STATUS)."""
    if len(states) > 65535:
        raise CodecError("a tree of more than 65535 nodes")
    msgs = []
    for first in range(0, max(1, len(states)), BT_NODES_PER_MESSAGE):
        part = states[first:first + BT_NODES_PER_MESSAGE]
        packed = [0] * ((len(part) + 3) // 4)
        for k, s in enumerate(part):
            if not 0 <= int(s) <= 3:
                raise CodecError(f"node {first + k} has state {s}, expected 0..3")
            packed[k // 4] |= int(s) << (2 * (k % 4))
        msgs.append(make("ACW_BT_STATUS", time_usec=time_usec, tree_hash=tree, node_count=len(states),
                         first=first, states=packed))
    return msgs


def unpack_bt_states(msg: Message, into: list[int] | None = None) -> list[int]:
    """Node states of one ACW_BT_STATUS merged into `into` (a list of node_count states;
    created if None). Call once per part for trees above 800 nodes."""
    n = msg.node_count
    out = into if into is not None and len(into) == n else [0] * n
    for k in range(min(BT_NODES_PER_MESSAGE, n - msg.first)):
        out[msg.first + k] = (msg.states[k // 4] >> (2 * (k % 4))) & 3
    return out


# ---------------------------------------------------------------- traffic (separation)

TRAFFIC_PER_MESSAGE = 8  # ACW_TRAFFIC arrays hold 8 vehicles
NAN = float("nan")


class TrafficEntry(NamedTuple):
    """One vehicle of the traffic picture as it travels in ACW_TRAFFIC."""

    sysid: int
    position: tuple[float, float, float]
    goal: tuple[float, float, float] | None  # None: unknown
    state: MoveState = MoveState.MOVING
    priority: int = 0


def pack_traffic(entries: Sequence[TrafficEntry], target: tuple[int, int], time_usec: int = 0,
                 echo_seq: int = 0) -> list[Message]:
    """ACW_TRAFFIC messages (8 vehicles each) for one companion; one empty message for no
    traffic (it still carries the echo of the companion's last set-point)."""
    msgs = []
    starts = range(0, max(1, len(entries)), TRAFFIC_PER_MESSAGE)
    for k, first in enumerate(starts):
        part = entries[first:first + TRAFFIC_PER_MESSAGE]
        goals = [e.goal if e.goal is not None else (NAN, NAN, NAN) for e in part]
        pad = [0] * (TRAFFIC_PER_MESSAGE - len(part))
        fpad = [NAN] * (TRAFFIC_PER_MESSAGE - len(part))
        msgs.append(make(
            "ACW_TRAFFIC", target_system=target[0], target_component=target[1], time_usec=time_usec,
            count=len(part), sysid=[e.sysid for e in part] + pad,
            x=[e.position[0] for e in part] + fpad, y=[e.position[1] for e in part] + fpad,
            z=[e.position[2] for e in part] + fpad,
            goal_x=[g[0] for g in goals] + fpad, goal_y=[g[1] for g in goals] + fpad,
            goal_z=[g[2] for g in goals] + fpad,
            state=[int(e.state) for e in part] + pad, priority=[max(0, min(255, e.priority)) for e in part] + pad,
            part=k, parts=len(starts), echo_seq=echo_seq & 0xFFFF))
    return msgs


def unpack_traffic(msg: Message) -> list[TrafficEntry]:
    """The entries of one ACW_TRAFFIC; entries with sysid 0 (unused slots) or a non-finite
    position are dropped (a garbled or hostile message must not put a phantom vehicle anywhere);
    an unknown move state reads as moving (the most cautious: its path counts in full)."""
    out: list[TrafficEntry] = []
    for k in range(min(int(msg.count), TRAFFIC_PER_MESSAGE)):
        pos = (float(msg.x[k]), float(msg.y[k]), float(msg.z[k]))
        if int(msg.sysid[k]) == 0 or not all(map(math.isfinite, pos)):
            continue
        goal: tuple[float, float, float] | None = (float(msg.goal_x[k]), float(msg.goal_y[k]), float(msg.goal_z[k]))
        if not all(map(math.isfinite, goal)):  # type: ignore[arg-type]
            goal = None
        out.append(TrafficEntry(int(msg.sysid[k]), pos, goal, move_state_from_wire(int(msg.state[k])),
                                int(msg.priority[k])))
    return out


def move_state_from_wire(v: int) -> MoveState:
    try:
        return MoveState(v)
    except ValueError:
        return MoveState.MOVING


# ---------------------------------------------------------------- long text

TEXT_PART_BYTES = 200  # ACW_QUERY_REPLY.text is char[200]


def split_text(document: str, size: int = TEXT_PART_BYTES) -> list[bytes]:
    """UTF-8 parts of at most `size` bytes, never cutting a character."""
    raw = document.encode("utf-8")
    parts: list[bytes] = []
    while raw:
        cut = min(size, len(raw))
        while cut < len(raw) and (raw[cut] & 0xC0) == 0x80:  # inside a multi-byte char
            cut -= 1
        parts.append(raw[:cut])
        raw = raw[cut:]
    return parts or [b""]


def join_text(parts: Sequence[Message]) -> str:
    """The document from its ACW_QUERY_REPLY parts (any order; all must be present)."""
    by_index = {p.part: bytes(getattr(p, "_text_raw", b"")).split(b"\x00", 1)[0] for p in parts}
    return b"".join(by_index[i] for i in sorted(by_index)).decode("utf-8", errors="replace")
