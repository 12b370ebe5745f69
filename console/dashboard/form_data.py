"""Turning what the operator typed into a task intake dict, and back."""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from acw.tasks import Task, TaskError, task_from_dict
from acw.world import World

FORM_TYPES = ("inspect", "monitor", "deliver")


def parse_waypoints(text: str) -> list[list[float]]:
    """`0,0,2; 10,10,2`, `0,0,2 10,10,2`, `(0, 0, 2) (10, 10, 2)` or `0 0 2 10 10 2` → [[0,0,2], [10,10,2]]."""
    text = re.sub(r"\s*,\s*", ",", text.strip())
    if not text:
        return []
    if "," in text:
        groups = [g.strip("()[] ") for g in re.split(r"[;\s()\[\]]+", text) if g.strip("()[] ")]
        triples = [g.split(",") for g in groups]
    else:
        nums = [n for n in re.split(r"[;\s()\[\]]+", text) if n]
        triples = [nums[i:i + 3] for i in range(0, len(nums), 3)]
    out = []
    for i, parts in enumerate(triples):
        if len(parts) != 3 or not all(parts):
            raise TaskError(f"waypoint {i + 1} must be x,y,z, got {','.join(parts)!r}")
        try:
            out.append([float(p) for p in parts])
        except ValueError:
            raise TaskError(f"waypoint {i + 1} has a coordinate that is not a number: {','.join(parts)!r}") from None
    return out


def format_waypoints(wps: Any) -> str:
    return "; ".join(",".join(f"{float(c):g}" for c in w) for w in wps or ())


def build_task(fields: Mapping[str, str]) -> dict[str, Any]:
    """The intake dict from the form's raw strings. Raises TaskError on unparsable input."""
    ttype = fields.get("type", "")
    data: dict[str, Any] = {"id": fields.get("id", "").strip(), "type": ttype}
    if ttype == "inspect":
        data["waypoints"] = parse_waypoints(fields.get("waypoints", ""))
    elif ttype == "monitor":
        data["human"] = fields.get("human", "")
        data["distance"] = fields.get("distance", "").strip()
        data["number"] = fields.get("number", "").strip()
    elif ttype == "deliver":
        data["tool"] = fields.get("tool", "")
        data["human"] = fields.get("human", "")
    return data


def check(fields: Mapping[str, str], world: World, max_monitor_number: int = 8) -> tuple[dict[str, Any] | None, Task | None, str]:
    """(intake dict, validated task, reason). The dict is None if unparsable; the task None if invalid."""
    try:
        data = build_task(fields)
    except TaskError as e:
        return None, None, str(e)
    if not data["id"]:
        return data, None, "task id must be a non-empty string"
    try:
        task = task_from_dict(data, world, max_monitor_number=max_monitor_number)
    except TaskError as e:
        return data, None, str(e)
    return task.to_dict(), task, ""
