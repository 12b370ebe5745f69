"""The checked form of a scenario file: what the loader produces and the runner plays.

A leaf module (dataclasses only) so that the loader, the vocabulary registries, the
observation and the runner can all share these types without importing one another.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from acw.config import Fleet, PlannerConfig
from acw.world import World

# The subject "every vehicle of the fleet" (agent: all, vehicle: all, process: all, task: all).
ALL = "all"


class ScenarioError(ValueError):
    """A scenario file was refused: file, line and reason."""

    def __init__(self, file: str | Path, line: int, reason: str) -> None:
        self.file, self.line, self.reason = str(file), line, reason
        super().__init__(f"{self.file}:{line}: {reason}" if line else f"{self.file}: {reason}")


@dataclass(frozen=True)
class Condition:
    """Something the runner can check at any moment against what it observes.

    kind is a name of the condition registry (campaign/conditions.py); `subject` the agent /
    vehicle / task / process it is about (or "all"); `value` the expected value; `opts` any
    extra options.
    """

    kind: str
    subject: str = ""
    value: Any = None
    opts: dict[str, Any] = field(default_factory=dict)
    children: tuple[Condition, ...] = ()
    line: int = 0

    def describe(self) -> str:
        if self.kind in ("all_of", "any_of"):
            joiner = " and " if self.kind == "all_of" else " or "
            return "(" + joiner.join(c.describe() for c in self.children) + ")"
        if self.kind == "queue":
            return "queues " + ", ".join(f"{a}={q}" for a, q in self.value.items())
        if self.kind == "chaos_done":
            return "chaos done"
        extra = "".join(f" {k}={v}" for k, v in self.opts.items())
        return f"{self.subject} {self.kind} {self.value!r}{extra}".strip()


@dataclass(frozen=True)
class ScenarioStep:
    """One step of a scenario's timeline: a trigger, then an action, an expect or nothing."""

    index: int
    line: int
    name: str = ""
    at: float | None = None  # absolute sim seconds since the run started
    after: float | None = None  # sim seconds after the previous step ended
    wait_until: Condition | None = None
    timeout: float = 120.0  # for wait_until
    action: str | None = None
    args: Any = None
    expect: tuple[Condition, ...] = ()
    within: float = 30.0  # an expectation may take this long to become true
    note: str = ""

    def describe(self) -> str:
        if self.name:
            return self.name
        if self.action:
            return f"{self.action} {_short(self.args)}"
        if self.expect:
            return "expect " + "; ".join(c.describe() for c in self.expect)
        if self.wait_until:
            return "wait until " + self.wait_until.describe()
        return "wait"


def _short(v: Any) -> str:
    text = str(v) if not isinstance(v, dict) else ", ".join(f"{k}={x}" for k, x in v.items())
    return text if len(text) <= 70 else text[:67] + "..."


# The monitoring distance of the thesis's scenes (every Phase I/II monitoring task): the
# default of min_human_distance for a scenario that monitors nobody.
DEFAULT_HUMAN_DISTANCE = 1.5


@dataclass(frozen=True)
class Invariants:
    """Checked throughout a run."""

    no_empty_battery: bool = True
    min_separation: float | None = 0.5  # metres between airborne vehicles, away from pads
    # The companions' own clearance (planner config flight.clear_horizontal across AND
    # flight.clear_vertical up or down) between airborne vehicles, away from pads: stricter
    # than min_separation where it matters (two drones stacked over one point) and looser
    # where the design allows it (two cruise layers 0.6 m apart crossing).
    clearance: bool = False
    pad_radius: float = 2.0  # near a pad or station vehicles may be closer
    no_task_lost: bool = True
    clean_exit: bool = True
    # No companion images a waypoint of an inspection after the GCS has recorded it done (a
    # picture taken again, not the same picture reported again: campaign/images.py).
    no_image_repeated: bool = True
    # No airborne vehicle comes closer (3-D) to a human than min_human_distance minus
    # human_tolerance, except the one delivering a tool to that human (while it delivers and
    # handover_grace seconds after). The loader fills the first two
    # from the scenario (the smallest monitoring distance of its tasks; the companion's
    # arrival tolerance at a human, half the planner's near_human_extra); None: not checked.
    min_human_distance: float | None = DEFAULT_HUMAN_DISTANCE
    human_tolerance: float = 0.5
    # After its delivery the deliverer has this long (sim s) to fly off the hand-over point.
    handover_grace: float = 10.0

    @property
    def human_limit(self) -> float | None:
        """The distance a vehicle must keep from a human (None: not checked)."""
        if self.min_human_distance is None:
            return None
        return max(0.0, self.min_human_distance - self.human_tolerance)


@dataclass(frozen=True)
class ChaosFault:
    """One fault a `chaos:` section drew from the run's seed: the steps that inject it and
    undo it. The first step has an absolute `at`; the next ones `after` (sim seconds after the
    previous step of this fault ended), so a recovery delay is kept even when the injection
    itself was late. Faults of one `lane` (one process, link, human, ...) are played one
    after the other, so two faults never overlap on the same thing."""

    number: int  # 1-based, in order of scheduled time
    kind: str  # the chaos fault kind (campaign/chaos.py FAULT_KINDS)
    lane: str  # e.g. "agent uav_2", "gcs", "link uav_3", "human human_target_1"
    target: str  # the agent, vehicle, human, task id or "gcs"
    at: float  # scheduled injection, sim seconds of the timeline
    duration: float  # scheduled time until the last step (0: instantaneous)
    what: str  # one line for the report, e.g. "kill -9 uav_2, restart after 12.3 s"
    steps: tuple[ScenarioStep, ...]
    line: int  # the fault kind's line in the file


@dataclass(frozen=True)
class Chaos:
    """A scenario's `chaos:` section, drawn for one seed."""

    seed: int
    window: tuple[float, float]
    faults: tuple[ChaosFault, ...]
    line: int

    @property
    def steps(self) -> list[ScenarioStep]:
        return [s for f in self.faults for s in f.steps]


@dataclass
class Scenario:
    name: str
    path: Path
    description: str
    world: World
    fleet: Fleet  # without a port offset; the runner adds one
    world_path: Path
    planner_path: Path
    planner: PlannerConfig
    policy: str
    speedup: float
    seed: int
    time_limit: float
    agents_start_at: float
    auto_permit_after: float | None
    invariants: Invariants
    steps: list[ScenarioStep]
    agents: list[str]  # the fleet's vehicle ids, in order
    tasks: list[str]  # every task id the timeline adds (for "no acknowledged task lost")
    stub_options: dict[str, Any] = field(default_factory=dict)
    key: str = ""  # "" = a fresh key for the run
    # The header's `flight:` (keys of FlightLayers) and the planner config file's data with
    # it merged over the file's flight: section, which the runner writes to the run's
    # planner.yaml for every process. None: no `flight:`, the processes read planner_path.
    flight_override: dict[str, Any] | None = None
    planner_data: dict[str, Any] | None = None
    chaos: Chaos | None = None  # the `chaos:` section drawn for `seed`
