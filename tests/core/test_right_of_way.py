"""The separation protocol's rules, proved on two and three vehicles (docs/companion.md,
"Separation"): the companions' own `Negotiation` (acw.separation) against a toy GCS that
relays intents as the real one does (a picture built after a request arrived echoes it),
over links that drop and delay messages, under random interleavings of everything.

For each case of the rules, many seeded schedules check
- safety: no two vehicles' occupied volumes (a flying vehicle's whole path, a resting
  vehicle's point) ever come within the clearance, and
- no deadlock: every vehicle whose move can be flown at all has flown it in the end; the one
  whose target stays occupied never flies (it holds and is reported — the GCS's part).
"""

from __future__ import annotations

import random
from collections import deque
from dataclasses import dataclass, field

import pytest

from acw.separation import Clearance, MoveState, Negotiation, Step, Traffic, conflicts

C = Clearance(1.0, 0.5)
Vec3 = tuple[float, float, float]


@dataclass
class Vehicle:
    sysid: int
    priority: int
    pos: Vec3
    target: Vec3 | None  # None: it stays where it is (a vehicle working at a point)
    talk: Negotiation = field(init=False)
    state: MoveState = MoveState.HOLDING
    goal: Vec3 | None = None
    seq: int = 0
    flying: bool = False
    done: bool = False
    flew: bool = False
    # The picture as last received whole: entries, echo, rounds.
    others: list[Traffic] = field(default_factory=list)
    echo: int = -1
    rounds: int = 0

    def __post_init__(self) -> None:
        self.talk = Negotiation(C, self.priority, self.sysid)
        self.goal = self.pos
        self.done = self.target is None

    def occupied(self) -> tuple[Vec3, Vec3]:
        return (self.pos, self.target) if self.flying and self.target else (self.pos, self.pos)

    def parts(self) -> list[tuple[Vec3, Vec3]]:
        assert self.target is not None
        return [(self.pos, self.target)]


class World:
    """Vehicles, a GCS holding their latest intents, and lossy FIFO links between them."""

    def __init__(self, vehicles: list[Vehicle], rng: random.Random, loss: float) -> None:
        self.v = {x.sysid: x for x in vehicles}
        self.rng, self.loss = rng, loss
        self.intents: dict[int, tuple[Vec3 | None, MoveState, int, int]] = {
            x.sysid: (x.pos, x.state, 0, x.priority) for x in vehicles}
        self.up: dict[int, deque] = {s: deque() for s in self.v}  # companion → GCS
        self.down: dict[int, deque] = {s: deque() for s in self.v}  # GCS → companion

    # -- the GCS ------------------------------------------------------------------
    def picture_for(self, sysid: int) -> tuple[list[Traffic], int]:
        out = []
        for s, x in self.v.items():
            if s == sysid:
                continue
            goal, state, _, prio = self.intents[s]
            # Telemetry: where the vehicle is; a flying one is still at its start or farther on
            # its path: the start keeps the whole path in the picture (as a late position does).
            out.append(Traffic(f"vehicle {s}", x.pos, goal, state, prio, s))
        return out, self.intents[sysid][2]

    def send_picture(self, sysid: int) -> None:
        self.down[sysid].append(self.picture_for(sysid))

    def gcs_receive(self, sysid: int) -> None:
        goal, state, seq, prio = self.up[sysid].popleft()
        self.intents[sysid] = (goal, state, seq, prio)
        if state is MoveState.REQUESTING:
            self.send_picture(sysid)  # at once, echoing the request

    # -- a companion --------------------------------------------------------------
    def announce(self, x: Vehicle, goal: Vec3, state: MoveState) -> int:
        x.goal, x.state, x.seq = goal, state, x.seq + 1
        self.up[x.sysid].append((goal, state, x.seq, x.priority))
        return x.seq

    def companion_receive(self, sysid: int) -> None:
        x = self.v[sysid]
        x.others, x.echo = self.down[sysid].popleft()
        x.rounds += 1

    def look(self, x: Vehicle) -> None:
        if x.done or x.flying:
            return
        step = x.talk.look(x.parts(), x.others, x.echo, x.rounds)
        if step is Step.ASK:
            x.talk.asked(self.announce(x, x.target, MoveState.REQUESTING), x.rounds)
        elif step is Step.HOLD and x.state is not MoveState.HOLDING:
            self.announce(x, x.pos, MoveState.HOLDING)
        elif step is Step.WAIT and x.talk.asked_seq is not None and self.rng.random() < 0.2:
            self.up[x.sysid].append((x.target, MoveState.REQUESTING, x.seq, x.priority))  # the repeat
        elif step is Step.GO:
            x.flying = x.flew = True
            self.announce(x, x.target, MoveState.MOVING)

    def arrive(self, x: Vehicle) -> None:
        assert x.target is not None
        x.pos, x.flying, x.done = x.target, False, True

    # -- the schedule -------------------------------------------------------------
    def step(self) -> None:
        r = self.rng
        choices: list = []
        for s, x in self.v.items():
            choices.append(("look", s))
            if self.up[s]:
                choices.append(("up", s))
            if self.down[s]:
                choices.append(("down", s))
            if x.flying:
                choices.append(("arrive", s))
        choices.append(("beat", 0))
        kind, s = r.choice(choices)
        if kind in ("up", "down") and r.random() < self.loss:
            (self.up if kind == "up" else self.down)[s].popleft()  # lost on the way
        elif kind == "up":
            self.gcs_receive(s)
        elif kind == "down":
            self.companion_receive(s)
        elif kind == "arrive":
            if r.random() < 0.3:
                self.arrive(self.v[s])
        elif kind == "beat":
            for t in self.v:
                self.send_picture(t)
            for x in self.v.values():  # the beacon repeats every intent
                if x.goal is not None:
                    self.up[x.sysid].append((x.goal, x.state, x.seq, x.priority))
        else:
            self.look(self.v[s])

    def check_safety(self) -> None:
        xs = list(self.v.values())
        for i, a in enumerate(xs):
            for b in xs[i + 1:]:
                if a.flying or b.flying:
                    a0, a1 = a.occupied()
                    b0, b1 = b.occupied()
                    assert not conflicts(a0, a1, b0, b1, C), (a, b)


def play(make: callable, seeds: int = 60, steps: int = 3000, loss: float = 0.2) -> list[list[Vehicle]]:
    finals = []
    for seed in range(seeds):
        world = World(make(), random.Random(seed), loss)
        for _ in range(steps):
            world.step()
            world.check_safety()
            if all(x.done for x in world.v.values()):
                break
        finals.append(list(world.v.values()))
    return finals


def all_flew(finals: list[list[Vehicle]]) -> None:
    for vs in finals:
        assert all(x.done for x in vs), [(x.sysid, x.state, x.talk.blocker) for x in vs if not x.done]


# ---------------------------------------------------------------- two vehicles

def test_two_crossing_requests_at_once_one_goes_first_then_the_other() -> None:
    """Rules 1–3: both ask for crossing paths; whatever the interleaving, never both fly."""
    all_flew(play(lambda: [Vehicle(1, 2, (0, 0, 5), (10, 0, 5)), Vehicle(2, 2, (5, -5, 5), (5, 5, 5))]))


@pytest.mark.parametrize("prio", [(2, 2), (1, 3), (3, 1)])
def test_two_requests_for_the_same_column_by_priority_then_sysid(prio: tuple[int, int]) -> None:
    """Same column, opposite ways (one climbs, one descends); priorities equal, or either
    way round: one goes, the other withdraws, and goes once the first is through."""
    finals = play(lambda: [Vehicle(1, prio[0], (4, 4, 2), (4, 4, 20)), Vehicle(2, prio[1], (4.3, 4, 15), (40, 4, 15))])
    all_flew(finals)


def test_a_vehicle_resting_in_the_way_is_waited_for_until_it_leaves() -> None:
    """A's path passes B's point; B leaves first (its own move is clear of A), then A."""
    all_flew(play(lambda: [Vehicle(1, 3, (0, 0, 5), (10, 0, 5)), Vehicle(2, 1, (5, 0.2, 5), (5, 30, 5))]))


def test_a_vehicle_that_stays_is_never_flown_into() -> None:
    """B works at A's target and never leaves (no companion, or a long task): A never flies,
    it holds with B named as the blocker (what it reports to the GCS)."""
    for vs in play(lambda: [Vehicle(1, 3, (0, 0, 5), (10, 0, 5)), Vehicle(2, 1, (10, 0.4, 5.2), None)], seeds=30,
                   steps=1500):
        a = vs[0]
        assert not a.flew and a.talk.blocker is not None and a.talk.blocker.sysid == 2


def test_a_vehicle_without_companion_is_an_obstacle_on_its_last_path() -> None:
    """Relayed as NO_COMPANION with the goal it was last sent to: its whole path blocks."""
    talk = Negotiation(C, 3, 1)
    ghost = Traffic("vehicle 2", (0, 10, 5), (20, 10, 5), MoveState.NO_COMPANION, 0, 2)
    assert talk.look([((10, 0, 5), (10, 20, 5))], [ghost], -1, 1) is Step.HOLD
    assert talk.blocker == ghost


@pytest.mark.parametrize("sysids", [(1, 2), (2, 1)])
def test_two_landings_on_one_pad_the_second_never_comes_down_on_the_first(sysids: tuple[int, int]) -> None:
    """Two vehicles over one pad, a layer apart, each asking to land on it: the lower one may
    go (the upper one is above its path); once down it stands there, relayed LANDED, and the
    upper one's descent is never flown — it holds, the lander named (reported to the GCS)."""

    class Pad(World):
        def arrive(self, x: Vehicle) -> None:
            super().arrive(x)
            if x.target is not None and x.target[2] == 0.0:  # touched down: on the pad
                self.intents[x.sysid] = (None, MoveState.LANDED, x.seq, x.priority)

    pad = (0.0, 0.0, 0.0)
    lo, hi = sysids  # either may have the right of way
    for seed in range(40):
        world = Pad([Vehicle(lo, 0, (0.2, 0, 4.1), pad), Vehicle(hi, 0, (-0.2, 0, 4.7), pad)], random.Random(seed), 0.2)
        for _ in range(1500):
            world.step()
            world.check_safety()
        low, high = world.v[lo], world.v[hi]
        assert low.done, seed
        assert not high.flew and high.talk.blocker is not None and high.talk.blocker.sysid == lo, seed


# ---------------------------------------------------------------- three vehicles

def test_three_paths_through_one_point() -> None:
    all_flew(play(lambda: [Vehicle(1, 2, (-10, 0, 5), (10, 0, 5)), Vehicle(2, 2, (0, -10, 5), (0, 10, 5)),
                           Vehicle(3, 1, (-7, -7, 5), (7, 7, 5))]))


def test_three_requests_in_a_cycle_of_conflicts() -> None:
    """A crosses B, B crosses C, C crosses A: the vehicle with the most right of way among
    the requesters goes, the others withdraw, and so on — no cycle of waiting."""
    all_flew(play(lambda: [Vehicle(1, 2, (0, 0, 5), (10, 0, 5)), Vehicle(2, 2, (8, -4, 5), (8, 8, 5)),
                           Vehicle(3, 2, (12, 6, 5), (-2, 2, 5))]))


def test_a_chain_of_vehicles_each_resting_in_the_next_ones_way() -> None:
    """A's path passes B's point, B's passes C's, C is free: C, then B, then A."""
    all_flew(play(lambda: [Vehicle(1, 3, (0, 0, 5), (10, 0, 5)), Vehicle(2, 2, (5, 0.3, 5), (5, 10, 5)),
                           Vehicle(3, 1, (5.2, 10, 5.1), (30, 10, 5))]))


def test_stacked_waypoints_a_climb_and_a_descent_through_each_other() -> None:
    """One inspection's points at 6 m and 12 m over the same spot: one inspector leaves the
    12 m point for its layer while another descends from its layer through it to 6 m — never
    at once (the case that brought two drones 0.1 m apart when holds judged stale pictures)."""
    all_flew(play(lambda: [Vehicle(1, 2, (4, 4, 12), (14, 4, 16)), Vehicle(2, 2, (4, 4, 17), (4, 4, 6)),
                           Vehicle(3, 2, (20, 4, 14), (20, 4, 6))]))


def test_right_of_way_is_a_total_order() -> None:
    from acw.separation import has_right_of_way
    for p1, s1, p2, s2 in [(1, 1, 1, 2), (3, 9, 1, 1), (2, 4, 2, 3)]:
        assert has_right_of_way(p1, s1, p2, s2) != has_right_of_way(p2, s2, p1, s1)
