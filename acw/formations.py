"""Monitoring formations (thesis §4.3.3, docs/design.md §4): chosen from the number of ACWs.

Shared by the planner (which picks formation and slot to minimise travel) and the
companion (which flies to its slot around the human and follows the human).
"""

from __future__ import annotations

import math

from acw.geometry import Vec3

FORMATIONS = ("line", "pair", "triangle", "square", "circle")

# Height of the monitoring slots above the human's reference point: high enough to see
# the worker, low enough to stay near them.
SLOT_HEIGHT = 2.0


def formation_for(count: int) -> str:
    """1 → line, 2 → opposite pair, 3 → triangle, 4 → square, 5+ → circle."""
    if count <= 1:
        return "line"
    return {2: "pair", 3: "triangle", 4: "square"}.get(count, "circle")


def slot_offset(formation: str, count: int, slot: int, distance: float) -> Vec3:
    """Offset of slot `slot` of `count` from the human, `distance` metres away horizontally."""
    if formation not in FORMATIONS:
        raise ValueError(f"unknown formation {formation!r}")
    count = max(1, count)
    # Every formation is a regular polygon on the circle of radius `distance`; the first
    # slot faces east (+x). "line" with one slot is a single point.
    angle = 2 * math.pi * (slot % count) / count
    return (distance * math.cos(angle), distance * math.sin(angle), SLOT_HEIGHT)


def slot_position(human: Vec3, formation: str, count: int, slot: int, distance: float) -> Vec3:
    dx, dy, dz = slot_offset(formation, count, slot, distance)
    return (human[0] + dx, human[1] + dy, human[2] + dz)
