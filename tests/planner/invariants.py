"""Checks every plan must pass, whatever the policy (used by the property tests)."""

from __future__ import annotations

from collections import Counter

from acw.energy import nearest_pad, trip_to_pad
from acw.tasks import AcwType, TaskType
from gcs.planner import Plan, Snapshot
from gcs.planner.default import CUT_NOTE


def check_plan(snap: Snapshot, p: Plan, *, feasible: bool) -> None:
    tasks = {t.id: t for t in snap.tasks}
    arrival = {t.id: i for i, t in enumerate(snap.tasks)}
    types = {a.id: a.type for a in snap.agents}
    assert list(p.queues) == [a.id for a in snap.agents]
    pending = [t for t, _ in p.pending]
    assert len(pending) == len(set(pending)) and all(r for _, r in p.pending)
    holders: dict[str, list[str]] = {}
    for aid, q in p.queues.items():
        ids = [e.id for e in q]
        # A task appears once, but an inspection may come in parts, a recharge between each two.
        for n, e in enumerate(q):
            later = [m for m in range(n + 1, len(q)) if q[m].id == e.id]
            if later:
                assert e.type is TaskType.INSPECT, f"{aid} has a task twice: {ids}"
                assert any(q[m].type is TaskType.RECHARGE for m in range(n + 1, later[0])), \
                    f"{aid}: parts of {e.id} with no recharge between: {ids}"
        ops = [e for e in q if e.type is not TaskType.RECHARGE]
        # Capabilities (thesis §3.1.3).
        for e in ops:
            assert e.task == tasks[e.id], "queue entries carry the snapshot's task"
            if e.type is TaskType.DELIVER:
                assert types[aid] is AcwType.PHYSICAL
            if aid not in holders.get(e.id, []):
                holders.setdefault(e.id, []).append(aid)
        # Priorities: Deliver > Inspect > Monitor, first come first served within a type.
        keys = [(-e.task.priority, arrival[e.id]) for e in ops]
        assert keys == sorted(keys), f"{aid} queue out of priority order: {ids}"
        for e in q:
            if e.type is TaskType.RECHARGE:
                assert e.task.pad in snap.world.charging_pads
                full = snap.config.recharge_target
                if snap.config.recharge_mode == "full":
                    assert e.task.target_level == full
                else:  # charged to what follows, never above the full level
                    assert snap.config.energy.reserve < e.task.target_level <= full
    # No task lost or duplicated beyond what multi-agent tasks need.
    for tid, t in tasks.items():
        assert (tid in holders) != (tid in pending), f"{tid} must be queued or pending, not both/neither"
        got = holders.get(tid, [])
        if t.type is TaskType.DELIVER:
            assert len(got) <= 1
        # A queue its pads cannot serve in time is cut before the entry it cannot fly (noted):
        # the task keeps the parts before the cut, the rest waits for a later plan.
        cut = (tid, CUT_NOTE) in p.warnings
        if t.type is TaskType.INSPECT and got:
            entries = [e for aid in got for e in p.queues[aid] if e.id == tid]
            assert len(got) <= snap.config.max_inspectors
            planned = Counter(w for e in entries for w in e.waypoints)
            if cut:
                assert not planned - Counter(t.waypoints)
            else:
                assert planned == Counter(t.waypoints)
            assert all(e.waypoints for e in entries)
            assert all(set(e.agents) >= set(got) if cut else set(e.agents) == set(got) for e in entries)
        elif t.type is TaskType.MONITOR and got:
            entries = [e for aid in got for e in p.queues[aid] if e.id == tid]
            assert len(got) <= t.number
            slots = sorted(e.slot for e in entries)
            if cut:
                assert len(set(slots)) == len(slots) and all(0 <= x < len(entries[0].agents) for x in slots)
            else:
                assert slots == list(range(len(got)))
    # Battery feasibility with the reserve, by the shared energy model.
    model = snap.config.energy
    if feasible:
        assert not any(s.dropped for s in p.timeline), [s for s in p.timeline if s.dropped]
        for s in p.timeline:
            agent = snap.agent(s.agent)
            m = model.scaled(agent.drain_ratio) if agent.drain_ratio != 1.0 else model
            if s.type is TaskType.RECHARGE:
                assert s.battery_after >= -1e-9
            else:
                pad = nearest_pad(snap.world, s.end)
                assert pad is not None
                # A tool is only held at the end of a delivery that never completes, so no payload.
                assert s.battery_after - trip_to_pad(m, s.end, pad[1]) >= m.reserve - 1e-9
        for aid, q in p.queues.items():  # monitoring never ends: it can only be last
            mons = [i for i, e in enumerate(q) if e.type is TaskType.MONITOR]
            assert mons in ([], [len(q) - 1])
            agent = snap.agent(aid)
            if q and not agent.battery_enough:
                assert q[0].type is TaskType.RECHARGE


def assert_pad_slots_apart(p) -> None:
    """One vehicle per pad at a time: the recharges of a plan's timeline, from touch-down to
    take-off (for ever when nothing follows), never overlap on a pad."""
    last = {}
    for aid, q in p.queues.items():
        if q:
            last[aid] = q[-1].id
    slots: dict[str, list[tuple[float, float, str]]] = {}
    for s in p.timeline:
        if s.type is TaskType.RECHARGE and not s.dropped:
            end = float("inf") if last.get(s.agent) == s.task_id else s.finish
            slots.setdefault(s.pad, []).append((s.landed, end, s.agent))
    for pad, got in slots.items():
        got.sort()
        for (a0, a1, who), (b0, b1, other) in zip(got, got[1:]):
            assert b0 >= a1 - 1e-6 or who == other, f"{pad}: {who} [{a0:.1f}, {a1:.1f}] and {other} [{b0:.1f}, {b1:.1f}] overlap"
