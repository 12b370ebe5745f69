"""The scenario loader's state and typed getters, shared by the header, step, action and
condition parsers.

Every getter refuses a bad value with a ScenarioError carrying the file, the line of the
offending node and the reason, so an operator's typo is reported before anything starts.
"""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

from acw.config import PlannerConfig
from acw.world import World
from campaign.model import ALL, ScenarioError
from campaign.yamlmarks import LDict, LList


class Parser:
    """Parser state: the file, the world/fleet for name checks, the tasks added so far."""

    def __init__(self, file: Path) -> None:
        self.file = file
        self.world: World | None = None
        self.agents: list[str] = []
        self.tasks: dict[str, str] = {}  # id -> type, in order of first addition
        self.waypoints: dict[str, int] = {}  # inspection id -> its number of waypoints (latest add or change)
        self.rogue: set[str] = set()  # ids only ever sent by rogue_intake (must stay unknown)
        self.humans: set[str] = set()
        self.planner: PlannerConfig | None = None
        # Draws of generate_tasks: seeded with the scenario's seed once the header is read.
        self.rng = random.Random(0)
        self.chaos = False  # the scenario has a chaos: section (its {chaos: done} condition is known)

    @property
    def the_world(self) -> World:
        """The scenario's world (always loaded before any step is parsed)."""
        assert self.world is not None, "the header is parsed before the timeline"
        return self.world

    @property
    def the_planner(self) -> PlannerConfig:
        """The scenario's planner config (always loaded before any step is parsed)."""
        assert self.planner is not None, "the header is parsed before the timeline"
        return self.planner

    def err(self, line: int, reason: str) -> ScenarioError:
        return ScenarioError(self.file, line, reason)

    # typed getters -----------------------------------------------------------------------
    def number(self, m: LDict, key: str, *, min: float | None = None, allow_zero: bool = True) -> float:
        v = m[key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or v != v or v in (float("inf"), float("-inf")):
            raise self.err(m.line_of(key), f"{key}: expected a number, got {v!r}")
        if min is not None and (v < min or (not allow_zero and v == min)):
            raise self.err(m.line_of(key), f"{key}: must be {'>' if not allow_zero else '>='} {min:g}, got {v}")
        return float(v)

    def text(self, m: LDict, key: str) -> str:
        v = m[key]
        if not isinstance(v, str) or not v:
            raise self.err(m.line_of(key), f"{key}: expected a non-empty string, got {v!r}")
        return v

    def mapping(self, v: Any, line: int, what: str) -> LDict:
        if not isinstance(v, LDict):
            raise self.err(line, f"{what}: expected a mapping, got {kind_of(v)}")
        return v

    def only(self, m: LDict, allowed: set[str] | tuple[str, ...], what: str) -> None:
        for k in m:
            if k not in allowed:
                raise self.err(m.line_of(k), f"{what}: unknown key {k!r} (allowed: {', '.join(sorted(allowed))})")

    def agent(self, v: Any, line: int, *, allow_all: bool = True, what: str = "agent") -> str:
        if v == ALL and allow_all:
            return ALL
        if not isinstance(v, str) or v not in self.agents:
            raise self.err(line, f"unknown {what} {v!r} (fleet: {', '.join(self.agents)})")
        return v

    def agents_list(self, v: Any, line: int, what: str = "vehicle") -> list[str]:
        if isinstance(v, list):
            if not v:
                raise self.err(line, f"{what}: expected at least one id")
            return [self.agent(x, line_in(v, i, line), allow_all=False, what=what) for i, x in enumerate(v)]
        a = self.agent(v, line, what=what)
        return list(self.agents) if a == ALL else [a]

    def known_task(self, v: Any, line: int, *, allow_all: bool = False, allow_rogue: bool = False,
                   allow_pattern: bool = False) -> str:
        if (allow_all and v == ALL) or (allow_rogue and v in self.rogue):
            return str(v)
        if allow_pattern and isinstance(v, str) and any(c in v for c in "*?["):
            return v  # e.g. recharge_* for the planner's own Recharge tasks
        if not isinstance(v, str) or v not in self.tasks:
            known = ", ".join(self.tasks) or "none yet"
            raise self.err(line, f"unknown task {v!r}: no earlier step adds it (known: {known})")
        return v


def kind_of(v: Any) -> str:
    """What a YAML value is, in an error message's words."""
    names: dict[type, str] = {LDict: "a mapping", LList: "a list", str: "a string", bool: "a boolean"}
    return names.get(type(v), type(v).__name__)


def line_in(container: Any, key: Any, default: int) -> int:
    """The line of one entry of a mapping or list read from the file, else `default`."""
    if isinstance(container, LDict):
        return container.line_of(key)
    if isinstance(container, LList) and isinstance(key, int):
        return container.line_of(key)
    return default
