"""The traffic picture without sockets (gcs/traffic.py): who is in it, with which move state,
and what an intent changes (an immediate relay, a hold journaled)."""

from __future__ import annotations

from acw.link.codec import TrafficEntry
from acw.separation import MoveState
from gcs.registry import Telemetry
from gcs.traffic import IntentChange, TrafficBoard

IN_AIR, ON_GROUND = 2, 1
GOAL = (5.0, 5.0, 4.0)


def vehicle(sysid: int, pos=(1.0, 2.0, 4.0), landed=IN_AIR, seen=0.0) -> Telemetry:
    return Telemetry(sysid, position=pos, landed=landed, last_seen=seen)


def test_an_intent_is_relayed_with_its_state_priority_and_echo():
    b = TrafficBoard()
    assert b.on_intent(3, GOAL, MoveState.REQUESTING, 7, 2, now=0.0) == IntentChange(asks=True)
    assert b.echo(3) == 7 and b.echo(4) == 0
    assert b.picture([vehicle(3)], 1.0, live={3}) == [
        TrafficEntry(3, (1.0, 2.0, 4.0), GOAL, MoveState.REQUESTING, 2)]


def test_what_an_intent_asks():
    """A request — new or repeated — is owed an echo at once; a start or end of a hold is
    worth a journal line; nothing else asks anything."""
    b = TrafficBoard()
    b.on_intent(3, GOAL, MoveState.MOVING, 1, 2, now=0.0)
    assert b.on_intent(3, GOAL, MoveState.MOVING, 1, 2, now=1.0) == IntentChange(asks=False)  # the 1 Hz repeat
    assert b.on_intent(3, GOAL, MoveState.MOVING, 2, 2, now=1.1) == IntentChange(asks=False)  # a new seq
    assert b.on_intent(3, (1.0, 2.0, 4.0), MoveState.HOLDING, 3, 2, now=1.2) == IntentChange(False, hold=True)
    assert b.on_intent(3, (1.0, 2.0, 4.0), MoveState.HOLDING, 3, 2, now=1.3) == IntentChange(False)
    assert b.on_intent(3, GOAL, MoveState.REQUESTING, 4, 2, now=1.4) == IntentChange(True, hold=False)
    assert b.on_intent(3, GOAL, MoveState.REQUESTING, 4, 2, now=2.4) == IntentChange(True)  # a repeat: echo again
    assert not b.on_intent(3, (float("nan"),) * 3, MoveState.MOVING, 5, 2, now=1.5).asks
    assert b.intents[3].goal is None  # a NaN set-point is "none"


def test_a_silent_companion_leaves_its_vehicle_in_the_picture_with_its_last_goal():
    b = TrafficBoard()
    b.on_intent(3, GOAL, MoveState.MOVING, 1, 2, now=0.0)
    late = b.picture([vehicle(3, seen=9.0)], 10.0, live={3})  # intent 10 s old, agent still connected
    assert late == [TrafficEntry(3, (1.0, 2.0, 4.0), GOAL, MoveState.MOVING, 2)]  # a late repeat is not a death
    gone = b.picture([vehicle(3, seen=0.5)], 1.0, live=set())  # fresh intent, but the agent is lost
    assert gone[0].state is MoveState.NO_COMPANION and gone[0].goal == GOAL
    never = b.picture([vehicle(9, seen=0.5)], 1.0, live={3})  # no companion ever: position only
    assert never == [TrafficEntry(9, (1.0, 2.0, 4.0), None, MoveState.NO_COMPANION, 0)]


def test_late_telemetry_stays_and_a_request_from_the_ground_is_shown():
    b = TrafficBoard()
    assert [e.sysid for e in b.picture([vehicle(3, seen=0.0)], 29.0, live=set())] == [3]  # 29 s late
    assert b.picture([vehicle(3, seen=0.0)], 31.0, live=set()) == []  # 31 s: gone
    b.on_intent(3, GOAL, MoveState.REQUESTING, 1, 0, now=0.5)
    (e,) = b.picture([vehicle(3, pos=(1.0, 2.0, 0.0), landed=ON_GROUND)], 1.0, live={3})
    assert e.state is MoveState.REQUESTING


def test_vehicles_standing_on_the_ground_are_relayed_as_landed():
    """Pads are shared: who stands on one is in every picture, companion or not, at its
    position and without a set-point (whatever its companion last announced)."""
    b = TrafficBoard()
    on_pad = (-10.0, 10.0, 0.02)
    landed = TrafficEntry(3, on_pad, None, MoveState.LANDED, 0)
    assert b.picture([vehicle(3, pos=on_pad, landed=ON_GROUND)], 1.0, live=set()) == [landed]  # no companion
    b.on_intent(3, (-10.0, 10.0, 0.0), MoveState.MOVING, 4, 0, now=0.5)  # the landing it flew
    assert b.picture([vehicle(3, pos=on_pad, landed=ON_GROUND)], 1.0, live={3}) == [landed]
    # Without an EXTENDED_SYS_STATE, a vehicle this low counts as standing on the ground.
    (e,) = b.picture([vehicle(3, pos=(1.0, 2.0, 0.3), landed=0)], 1.0, live={3})
    assert e.state is MoveState.LANDED and e.goal is None
    # Landed, but silent for longer than SEEN_WITHIN: gone from the picture.
    assert b.picture([vehicle(3, pos=on_pad, landed=ON_GROUND, seen=0.0)], 31.0, live={3}) == []
    # The same vehicle airborne again is relayed with its intent, as before.
    b.on_intent(3, GOAL, MoveState.MOVING, 5, 2, now=1.0)
    (e,) = b.picture([vehicle(3, pos=(-10.0, 10.0, 3.0), landed=IN_AIR, seen=1.0)], 1.5, live={3})
    assert (e.state, e.goal, e.priority) == (MoveState.MOVING, GOAL, 2)
