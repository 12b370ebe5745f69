"""acw.separation: when two swept paths come too close, for the moves of layered flight
(level cruises, vertical climbs and descents, hovering points), the traffic codec, and the
flight config's separation keys."""

from __future__ import annotations

import math

import pytest

from acw.config import ConfigError, parse_planner
from acw.dialect import mavlink
from acw.link import codec
from acw.separation import (
    Clearance,
    HoldReason,
    MoveState,
    Traffic,
    conflicts,
    first_blocker,
    segment_gap_2d,
    spot_taken,
)

C = Clearance(horizontal=1.0, vertical=0.5)


def test_level_cruises_on_neighbouring_layers_never_conflict() -> None:
    # Crossing paths 0.6 m apart in height (one layer): clear, however they cross.
    assert not conflicts((0, -10, 4.0), (0, 10, 4.0), (-10, 0, 4.6), (10, 0, 4.6), C)
    # The same crossing at one height conflicts.
    assert conflicts((0, -10, 4.0), (0, 10, 4.0), (-10, 0, 4.2), (10, 0, 4.2), C)


def test_a_descent_through_a_cruise_conflicts_only_where_they_meet() -> None:
    cruise = ((-10, 0, 5.0), (10, 0, 5.0))
    assert conflicts((0.5, 0, 8.0), (0.5, 0, 3.0), *cruise, C)  # the column stands on the cruise line
    assert not conflicts((0, 2.0, 8.0), (0, 2.0, 3.0), *cruise, C)  # 2 m beside it
    assert not conflicts((0.5, 0, 8.0), (0.5, 0, 6.0), *cruise, C)  # stops 1 m above it


def test_a_hovering_vehicle_blocks_a_descent_onto_it_but_not_a_cruise_above() -> None:
    hover = ((10.2, 10, 2.9), (10.2, 10, 2.9))
    assert conflicts((10, 10, 3.5), (10, 10, 2.0), *hover, C)
    assert not conflicts((0, 10, 3.5), (10, 10, 3.5), *hover, C)  # 0.6 m above it
    assert not conflicts((0, 10, 3.4), (10, 10, 3.4), (10.2, 10, 2.9), (10.2, 10, 2.9), Clearance(1.0, 0.4))


def test_the_vertical_gap_is_strict_at_the_clearance() -> None:
    # Exactly `vertical` apart: not a conflict (layers a clearance apart must never block).
    assert not conflicts((0, 0, 3.5), (10, 0, 3.5), (5, 0, 3.0), (5, 0, 3.0), C)
    assert conflicts((0, 0, 3.49), (10, 0, 3.49), (5, 0, 3.0), (5, 0, 3.0), C)


def test_parallel_and_crossing_segment_gaps() -> None:
    assert segment_gap_2d((0, 0), (10, 0), (0, 1), (10, 1)) == pytest.approx(1.0)
    assert segment_gap_2d((0, 0), (10, 0), (5, -1), (5, 1)) == 0.0
    assert segment_gap_2d((0, 0), (1, 0), (3, 0), (4, 0)) == pytest.approx(2.0)
    assert segment_gap_2d((0, 0), (0, 0), (3, 4), (3, 4)) == pytest.approx(5.0)  # two points


def test_first_blocker_names_the_vehicle_in_the_way() -> None:
    others = [Traffic("far", (30, 30, 3.0)), Traffic("in the way", (5, 0.3, 10.0), (5, 0.3, 2.0))]
    assert first_blocker((0, 0, 4.0), (10, 0, 4.0), others, C).name == "in the way"
    assert first_blocker((0, 5, 4.0), (10, 5, 4.0), others, C) is None
    assert first_blocker((0, 0, 4.0), (10, 0, 4.0), [], C) is None


def test_traffic_round_trip_in_messages_of_eight() -> None:
    entries = [codec.TrafficEntry(i + 1, (float(i), -float(i), 3.0 + i), None if i % 2 else (1.0, 2.0, 3.0),
                                  MoveState(i % 5), i % 4) for i in range(11)]
    msgs = codec.pack_traffic(entries, (3, 191), 42, echo_seq=7)
    assert [m.count for m in msgs] == [8, 3]
    assert [(m.part, m.parts, m.echo_seq, m.time_usec) for m in msgs] == [(0, 2, 7, 42), (1, 2, 7, 42)]
    back = [e for m in msgs for e in codec.unpack_traffic(m)]
    assert [e.sysid for e in back] == [e.sysid for e in entries]
    for e, b in zip(entries, back):
        assert b.position == pytest.approx(e.position) and (e.goal is None) == (b.goal is None)
        assert (b.state, b.priority) == (e.state, e.priority)
    # No traffic is still a picture: one empty message carrying the echo.
    (empty,) = codec.pack_traffic([], (3, 191), echo_seq=5)
    assert (empty.count, empty.parts, empty.echo_seq) == (0, 1, 5) and codec.unpack_traffic(empty) == []


PAD = (-10.0, 10.0, 0.0)
LOWEST_LAYER = 3.5


def test_a_vehicle_on_the_ground_blocks_a_descent_onto_it_and_no_cruise() -> None:
    """Relayed LANDED at its position, no set-point: pads are shared, the ground is below
    every layer."""
    landed = Traffic("on the pad", (PAD[0] + 0.4, PAD[1], 0.02), None, MoveState.LANDED, 0, 7)
    assert first_blocker((PAD[0], PAD[1], 4.1), PAD, [landed], C) is landed  # the landing onto it
    assert first_blocker((-20, 10, 3.5), (0, 10, 3.5), [landed], C) is None  # the lowest layer, right over it
    assert first_blocker((PAD[0] + 2.5, PAD[1], 4.1), (PAD[0] + 2.5, PAD[1], 0.0), [landed], C) is None  # beside


def test_who_has_a_pad() -> None:
    """On it, taking off from it or landing on it (low, within the clearance), or going to a
    set-point over it at any height; not a vehicle cruising across its column at its layer."""
    def taken(*others: Traffic) -> Traffic | None:
        return spot_taken(PAD, others, C, LOWEST_LAYER)

    standing = Traffic("a", (PAD[0] + 0.9, PAD[1], 0.0), None, MoveState.LANDED, 0, 2)
    lifting = Traffic("b", (PAD[0], PAD[1], 1.5), (PAD[0], PAD[1], 3.0), MoveState.MOVING, 0, 3)
    landing = Traffic("c", (PAD[0] + 2.5, PAD[1], 4.7), (PAD[0], PAD[1], 4.7), MoveState.MOVING, 0, 4)
    asking = Traffic("d", (PAD[0], PAD[1], 4.7), (PAD[0], PAD[1], 0.0), MoveState.REQUESTING, 0, 5)
    crossing = Traffic("e", (PAD[0] - 5, PAD[1], 4.1), (PAD[0] + 5, PAD[1], 4.1), MoveState.MOVING, 0, 6)
    waiting = Traffic("f", (PAD[0] + 2.5, PAD[1], 4.1), (PAD[0] + 2.5, PAD[1], 4.1), MoveState.HOLDING, 0, 8)
    beside = Traffic("g", (PAD[0] + 1.5, PAD[1], 0.0), None, MoveState.LANDED, 0, 9)
    for who in (standing, lifting, landing, asking):
        assert taken(who) is who, who
    assert taken(crossing, waiting, beside) is None
    assert taken(crossing, standing) is standing


def test_move_states_and_hold_reasons_are_the_dialects() -> None:
    for v in MoveState:
        assert getattr(mavlink, f"ACW_MOVE_STATE_{v.name}") == v.value
    for r in HoldReason:
        assert getattr(mavlink, f"ACW_BLOCKED_REASON_{r.name}") == r.value


def test_a_garbled_traffic_entry_is_dropped_not_believed() -> None:
    (msg,) = codec.pack_traffic([codec.TrafficEntry(5, (1.0, 2.0, 3.0), None),
                                 codec.TrafficEntry(6, (4.0, 5.0, 6.0), (1.0, 1.0, 1.0))], (3, 191))
    msg.x[0] = math.inf
    msg.goal_z[1] = math.nan
    msg.state[1] = 77  # no such move state: read as moving, the most cautious
    assert codec.unpack_traffic(msg) == [(6, (4.0, 5.0, 6.0), None, MoveState.MOVING, 0)]
    msg.count = 200  # more than the arrays hold
    assert len(codec.unpack_traffic(msg)) == 1


def test_separation_config_keys() -> None:
    f = parse_planner({"flight": {"count": 4, "spacing": 0.6, "clear_horizontal": 2.0, "max_hold": 5}}).flight
    assert f.clearance == Clearance(2.0, 0.5) and f.max_hold == 5
    with pytest.raises(ConfigError, match="clear_vertical"):
        parse_planner({"flight": {"count": 4, "spacing": 0.6, "clear_vertical": 0.7}})
    with pytest.raises(ConfigError, match="max_hold"):
        parse_planner({"flight": {"max_hold": -1}})
    with pytest.raises(ConfigError, match="max_hold"):  # 0 used to mean "never hold": separation is not optional
        parse_planner({"flight": {"max_hold": 0}})


def test_a_cruise_is_judged_with_the_descent_at_its_end_a_climb_alone() -> None:
    from onboard.flight import parts_to_check

    # At the top of a climb: the cruise (at its layer's height) and the descent after it.
    assert parts_to_check((0, 0, 4.9), [(10, 0, 5.0), (10, 0, 3.0)]) == [((0, 0, 5.0), (10, 0, 5.0)),
                                                                        ((10, 0, 5.0), (10, 0, 3.0))]
    # At a waypoint: the climb alone, so a vehicle may always leave the spot it is on.
    assert parts_to_check((0, 0, 3.0), [(0, 0, 5.0), (10, 0, 5.0), (10, 0, 3.0)]) == [((0, 0, 3.0), (0, 0, 5.0))]
