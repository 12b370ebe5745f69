"""Inspections longer than one battery (docs/planner.md, "Long inspections"): routes cut around
recharges, recharges to the needed level, pads booked one vehicle at a time. Properties over
random power lines (hypothesis): every plan flies safely in its own replay, covers every
waypoint once (unless a part is noted for a later plan), never books a pad twice at once;
and the same planner with fragmentation off leaves such inspections pending."""

from __future__ import annotations

from dataclasses import replace

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from acw.config import ConfigError, parse_planner
from acw.energy import FULL_LEVEL
from acw.geometry import GeoOrigin
from acw.tasks import AcwType, Assignment, Task, TaskType
from acw.world import World
from gcs.planner import AgentState, Snapshot, evaluate, plan
from gcs.planner.pads import IDLE_TAKEOFF, replay
from gcs.planner.sim import make_context, pad_hop, recharge_task

from .invariants import assert_pad_slots_apart, check_plan

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])


def line_world(length: float, n_pads: int) -> World:
    """A straight power line along x with `n_pads` pads spread along it, 5 m off the line."""
    step = length / max(1, n_pads - 1)
    pads = {f"pad_{i + 1}": (round(step * i, 3) if n_pads > 1 else 0.0, -5.0, 0.0) for i in range(n_pads)}
    return World(GeoOrigin(0.0, 0.0, 0.0), (-50.0, -50.0, 0.0), (length + 50.0, 50.0, 40.0), pads,
                 {"park_1": (0.0, -15.0, 0.0)}, {}, {}, {"worker": (0.0, 30.0, 1.8)})


@st.composite
def lines(draw, config):
    """A line of 300-900 m with 2-4 pads, 1-5 inspectors on or near them, 10-150 waypoints."""
    length = draw(st.sampled_from([300.0, 600.0, 900.0]))
    n_pads = draw(st.integers(2, 4))
    world = line_world(length, n_pads)
    n_wps = draw(st.integers(10, 150))
    wps = tuple((round(length * i / (n_wps - 1), 3), 0.0, 10.0) for i in range(n_wps))
    pads = list(world.charging_pads.values())
    agents = []
    for i in range(draw(st.integers(1, 5))):
        pad = pads[draw(st.integers(0, n_pads - 1))]
        on_pad = draw(st.booleans())
        pos = pad if on_pad else (pad[0] + 3.0 * i, pad[1] + 2.0, 0.0)
        agents.append(AgentState(f"uav_{i + 1}", draw(st.sampled_from([AcwType.INSPECTION, AcwType.SAFETY])), pos,
                                 battery=draw(st.floats(0.3, 1.0)), drain_ratio=draw(st.sampled_from([1.0, 1.3]))))
    mode = draw(st.sampled_from(["needed", "full"]))
    cfg = replace(config, recharge_mode=mode, shared_pads=draw(st.booleans()))
    return Snapshot(tuple(agents), (Task("line", TaskType.INSPECT, waypoints=wps),), world, cfg)


def test_long_inspections_are_safe_in_their_own_replay(planner_config):
    """Battery feasibility with the reserve in the replay (no entry dropped), every waypoint
    planned once, recharge targets within (reserve, full], pad slots apart, the timeline
    what evaluate() replays."""

    @SETTINGS
    @given(lines(planner_config))
    def run(snap):
        p = plan(snap)
        check_plan(snap, p, feasible=True)
        assert_pad_slots_apart(p)
        assert evaluate(snap, p.queues).timeline == p.timeline

    run()


def test_a_line_of_several_batteries_completes_with_recharges_and_fragment_off_leaves_it_pending(planner_config):
    """120 waypoints along 1 km, 3 inspectors, 3 pads: about five batteries of work. Every
    inspector flies parts with recharges between; without fragmentation it stays pending."""
    world = line_world(1000.0, 3)
    wps = tuple((1000.0 * i / 119, 0.0, 10.0) for i in range(120))
    agents = tuple(AgentState(f"uav_{i + 1}", AcwType.INSPECTION, world.charging_pads[f"pad_{i + 1}"]) for i in range(3))
    snap = Snapshot(agents, (Task("line", TaskType.INSPECT, waypoints=wps),), world, planner_config)
    p = plan(snap)
    check_plan(snap, p, feasible=True)
    assert not p.pending
    for aid, q in p.queues.items():
        kinds = [e.type for e in q]
        assert kinds.count(TaskType.RECHARGE) >= 1 and kinds.count(TaskType.INSPECT) >= 2, (aid, kinds)
    # The completion counts the charging: the last image comes after every recharge before it.
    last_image = max(s.served for s in p.timeline if s.task_id == "line")
    assert last_image > max(s.finish for s in p.timeline if s.type is TaskType.RECHARGE and s.agent == "uav_1") - 1e-6
    off = plan(replace(snap, config=replace(planner_config, fragment=False)))
    assert [t for t, _ in off.pending] == ["line"]


def test_needed_charges_less_than_full_and_ends_no_later(planner_config):
    """50 waypoints along 100 m, one inspector: about two and a half batteries. The recharges
    charge only what the parts after them need, and the inspection ends sooner than with
    full charges."""
    world = line_world(100.0, 2)
    wps = tuple((100.0 * i / 49, 0.0, 10.0) for i in range(50))
    agents = (AgentState("uav_1", AcwType.INSPECTION, world.charging_pads["pad_1"]),)
    snap = Snapshot(agents, (Task("line", TaskType.INSPECT, waypoints=wps),), world, planner_config)
    needed = plan(snap)
    full = plan(replace(snap, config=replace(planner_config, recharge_mode="full")))
    levels = [e.task.target_level for q in needed.queues.values() for e in q if e.type is TaskType.RECHARGE]
    assert levels and min(levels) < planner_config.recharge_target
    assert all(e.task.target_level == planner_config.recharge_target
               for q in full.queues.values() for e in q if e.type is TaskType.RECHARGE)
    done = lambda p: max(s.served for s in p.timeline if s.task_id == "line")  # noqa: E731
    assert done(needed) < done(full) - 10.0
    check_plan(snap, needed, feasible=True)


def test_five_vehicles_two_pads_share_them_one_at_a_time(planner_config):
    """More vehicles than pads: every vehicle recharges, no pad holds two at once, some wait
    or go to the other pad."""
    world = line_world(400.0, 2)
    wps = tuple((400.0 * i / 99, 0.0, 10.0) for i in range(100))
    agents = tuple(AgentState(f"uav_{i + 1}", AcwType.INSPECTION, (10.0 * i, -8.0, 0.0), battery=0.6) for i in range(5))
    snap = Snapshot(agents, (Task("line", TaskType.INSPECT, waypoints=wps),), world,
                    replace(planner_config, shared_pads=True))
    p = plan(snap)
    check_plan(snap, p, feasible=True)
    assert not p.pending
    assert_pad_slots_apart(p)
    recharges = [s for s in p.timeline if s.type is TaskType.RECHARGE]
    assert len({s.agent for s in recharges}) >= 3 and {s.pad for s in recharges} == set(world.charging_pads)


def test_a_vehicle_standing_idle_on_a_pad_keeps_it(planner_config):
    """An idle vehicle on a pad holds it until it is charged full and gone (an empty one: far
    longer than the line takes): nobody is planned to land there meanwhile."""
    world = line_world(300.0, 2)
    wps = tuple((300.0 * i / 59, 0.0, 10.0) for i in range(60))
    # Its battery empty, it is given nothing (a vehicle out of order, or one the operator keeps).
    idle = AgentState("uav_9", AcwType.PHYSICAL, world.charging_pads["pad_1"], battery=0.0, on_pad="pad_1")
    worker = AgentState("uav_1", AcwType.INSPECTION, (2.0, -9.0, 0.0), battery=0.5)
    snap = Snapshot((idle, worker), (Task("line", TaskType.INSPECT, waypoints=wps),), world,
                    replace(planner_config, shared_pads=True))
    p = plan(snap)
    check_plan(snap, p, feasible=True)
    used = {e.task.pad for e in p.queues["uav_1"] if e.type is TaskType.RECHARGE}
    assert used == {"pad_2"}


@pytest.mark.parametrize("section, reason", [
    ({"target": "half"}, "recharge.target: unknown recharge target 'half' (choose from needed, full)"),
    ({"level": 0.1}, "recharge.level: the full level (0.1) must be above the energy reserve (0.15)"),
    ({"level": 1.5}, "recharge.level: must be <= 1.0, got 1.5"),
    ({"margin": -0.1}, "recharge.margin: must be >= 0.0, got -0.1"),
    ({"margin": 0.6}, "recharge.margin: must be <= 0.5, got 0.6"),
    ({"tagret": "full"}, "recharge.tagret: unknown key (allowed: level, margin, target)"),
    ("full", "recharge: expected a mapping, got str"),
])
def test_partial_charge_settings_are_validated(section, reason):
    with pytest.raises(ConfigError) as e:
        parse_planner({"recharge": section}, "planner.yaml")
    assert str(e.value) == f"planner.yaml: {reason}"


def test_the_old_recharge_target_key_names_where_it_went():
    with pytest.raises(ConfigError, match="recharge_target: unknown key: moved to recharge: {level: ...}"):
        parse_planner({"recharge_target": 0.9}, "planner.yaml")


def test_partial_charge_settings_are_read():
    c = parse_planner({"recharge": {"target": "full", "level": 0.9, "margin": 0.1}, "fragment": False})
    assert (c.recharge_mode, c.recharge_target, c.recharge_margin, c.fragment) == ("full", 0.9, 0.1, False)


def test_pads_not_shared_keep_every_recharge_on_a_pad_of_its_own(planner_config):
    """The shipped default (shared_pads: false): every recharge on the agent's own pad, no two
    agents ever planned on one pad, the agents beyond the pads planned no recharge."""

    @SETTINGS
    @given(lines(replace(planner_config, shared_pads=False)))
    def run(snap):
        snap = replace(snap, config=replace(snap.config, shared_pads=False))
        p = plan(snap)
        check_plan(snap, p, feasible=True)
        used: dict[str, set[str]] = {}
        for aid, q in p.queues.items():
            for e in q:
                if e.type is TaskType.RECHARGE:
                    used.setdefault(e.task.pad, set()).add(aid)
        assert all(len(who) == 1 for who in used.values()), used

    run()


@pytest.mark.parametrize("shared", [True, False])
def test_an_idle_vehicle_charged_full_leaves_its_pad_and_a_grounded_one_waits_undrained(planner_config, shared):
    """One pad. uav_9 stands on it idle at 90 %: with shared pads the companion charges it full
    and flies it to its station (docs/companion.md, "Pads"), so the pad is booked to it only
    until then, and uav_1 — on the ground at 20 %, below the reserve — is booked after it,
    waiting where it stands, not drained (it takes off when the pad will be free). Not shared,
    an idle vehicle keeps its pad for ever: uav_1's recharge cannot be served."""
    world = line_world(300.0, 1)
    pad = world.charging_pads["pad_1"]
    idle = AgentState("uav_9", AcwType.PHYSICAL, pad, battery=0.9, on_pad="pad_1")
    low = AgentState("uav_1", AcwType.INSPECTION, (20.0, -9.0, 0.0), battery=0.2)
    snap = Snapshot((idle, low), (), world, replace(planner_config, shared_pads=shared))
    ctx = make_context(snap)
    queue = [Assignment(recharge_task(1, "pad_1", 0.95), agents=("uav_1",))]
    got = replay(ctx, snap, {"uav_1": queue})
    (step,) = [s for s in got.steps if s.agent == "uav_1"]
    if not shared:
        assert step.dropped and not [b for b in got.bookings if b.agent == "uav_1"]
        return
    leaves = ctx.models["uav_9"].charge_time(0.9, FULL_LEVEL) + IDLE_TAKEOFF
    booked = {b.agent: b for b in got.bookings}
    assert booked["uav_9"].end == pytest.approx(leaves)
    assert not step.dropped and booked["uav_1"].start >= leaves - 1e-6
    flight = ctx.models["uav_1"].flight(low.position, pad)[0]
    assert step.energy == pytest.approx(flight)  # the wait cost nothing: it was on the ground
    assert_pad_slots_apart_bookings(got.bookings)


def assert_pad_slots_apart_bookings(bookings) -> None:
    by_pad: dict[str, list] = {}
    for b in bookings:
        by_pad.setdefault(b.pad, []).append(b)
    for slots in by_pad.values():
        slots.sort(key=lambda b: b.start)
        assert all(a.end <= b.start + 1e-6 for a, b in zip(slots, slots[1:]))


@pytest.mark.parametrize("battery", [0.2, 0.4])
def test_a_vehicle_that_cannot_hold_for_a_taken_pad_waits_landed_beside_it(planner_config, battery):
    """One pad, uav_9 charging on it (idle at 20 %: booked until full and gone). uav_1 flies in
    at 10 m: at 40 % it holds beside the pad for the whole wait; at 20 % the hold would take it
    below the reserve, so — as the companion's battery emergency does with no pad free — it
    holds down to the reserve, lands beside the pad, waits on the ground and hops on once the
    pad is free. Either way its recharge is served, never dropped, and no slot overlaps."""
    world = line_world(300.0, 1)
    pad = world.charging_pads["pad_1"]
    occupant = AgentState("uav_9", AcwType.PHYSICAL, pad, battery=0.2, on_pad="pad_1")
    low = AgentState("uav_1", AcwType.INSPECTION, (20.0, -9.0, 10.0), battery=battery)
    snap = Snapshot((occupant, low), (), world, replace(planner_config, shared_pads=True))
    ctx = make_context(snap)
    queue = [Assignment(recharge_task(1, "pad_1", 0.95), agents=("uav_1",))]
    got = replay(ctx, snap, {"uav_1": queue})
    (step,) = [s for s in got.steps if s.agent == "uav_1"]
    model = ctx.models["uav_1"]
    flight, flight_t = model.flight(low.position, pad)
    free = ctx.models["uav_9"].charge_time(0.2, FULL_LEVEL) + IDLE_TAKEOFF
    wait = free - flight_t
    assert not step.dropped
    booked = {b.agent: b for b in got.bookings}
    assert_pad_slots_apart_bookings(got.bookings)
    if battery == 0.4:
        assert step.energy == pytest.approx(flight + model.hover(wait))
        assert booked["uav_1"].start == pytest.approx(free)
        return
    assert battery - flight - model.hover(wait) < model.reserve  # it could not hold that long
    hop_e, hop_t = pad_hop(ctx, "uav_1", "pad_1", 0.0)
    assert hop_e > 0 and hop_t > 0
    assert step.energy == pytest.approx(battery - model.reserve + hop_e)
    assert booked["uav_1"].start == pytest.approx(free + hop_t)


@pytest.mark.parametrize("shared", [True, False])
def test_a_recharge_under_way_is_kept_when_nothing_follows_it_with_shared_pads(planner_config, shared):
    """uav_1 flies to pad_2 at 37 % for a recharge, its inspection part given to another: with
    shared pads an idle companion rests at its station uncharged, perhaps far along the line,
    so the recharge under way stays in its queue (booked as any other); with pads of its own
    it is dropped (an idle companion charges on its own pad anyway)."""
    world = line_world(600.0, 2)
    run = Assignment(recharge_task(1, "pad_2", 0.95), agents=("uav_1",))
    flying = AgentState("uav_1", AcwType.INSPECTION, (450.0, 0.0, 10.0), battery=0.37, queue=(run,),
                        running=run.id)
    snap = Snapshot((flying,), (), world, replace(planner_config, shared_pads=shared))
    p = plan(snap)
    check_plan(snap, p, feasible=True)
    if shared:
        assert [(e.type, e.task.pad) for e in p.queues["uav_1"]] == [(TaskType.RECHARGE, "pad_2")]
    else:
        assert p.queues["uav_1"] == ()
