"""`acw plan SNAPSHOT.yaml [--policy thesis|default] [--json]`: run the planner on a file.

Prints the allocation as the thesis's planner did (Code 5.12's "Agent id / Agent type /
Task list" lines) or as JSON. The snapshot format is in docs/planner.md; a broken file
exits with code 2 and a message naming file, key and reason.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from acw import paths
from acw.cliutil import die
from acw.config import ConfigError, _load_yaml, load_planner, load_world
from gcs.planner import POLICIES, Plan, Snapshot, plan
from gcs.planner.snapshot import snapshot_from_dict


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "plan",
        help="plan a snapshot (agents, tasks) and print the queues",
        description="Run the High-Level Planner once on a snapshot file and print each agent's "
                    "queue, the pending tasks and the objective (docs/planner.md).",
    )
    p.add_argument("snapshot", type=Path, metavar="SNAPSHOT.yaml",
                   help="agents, tasks and optionally the world file (e.g. missions/snapshots/phase2_code5_12.yaml)")
    p.add_argument("--policy", choices=POLICIES, default=None,
                   help="thesis: Code 4.7 with its bugs fixed; default: the optimising policy "
                        "(default: the planner config's policy)")
    p.add_argument("--planner-config", type=Path, default=paths.DEFAULT_PLANNER, metavar="FILE",
                   help="energy model, cost weights, limits (default: %(default)s)")
    p.add_argument("--json", action="store_true", help="print the plan as JSON")
    p.set_defaults(func=run)


def load_snapshot(path: str | Path, planner_config: str | Path | None = None) -> Snapshot:
    """Read a snapshot file; its `world:` path is relative to the file (default: bundled)."""
    path = Path(path)
    data = _load_yaml(path)
    config = load_planner(planner_config)
    world_path = paths.DEFAULT_WORLD
    if isinstance(data, dict) and "world" in data:
        w = data["world"]
        if not isinstance(w, str) or not w:
            raise ConfigError(path, "world", f"expected a file path, got {w!r}")
        world_path = Path(w) if Path(w).is_absolute() else path.parent / w
        if not world_path.exists():
            raise ConfigError(path, "world", f"no such file {str(world_path)!r}")
    return snapshot_from_dict(data, load_world(world_path), config, path)


def format_plan(p: Plan) -> str:
    lines = [f"[performTaskAllocation] Tasks Allocated (policy {p.policy}, objective {p.objective:.2f}):"]
    for aid, queue in p.queues.items():
        atype = p.agent_types.get(aid)
        lines.append(f"Agent id: {aid}")
        lines.append(f"    Agent type: {atype.thesis_name if atype else '?'}")
        lines.append(f"    Task list: ({len(queue)} tasks)")
        for e in queue:
            extra = ""
            if e.waypoints:
                extra = "  waypoints " + " ".join(f"({x:g}, {y:g}, {z:g})" for x, y, z in e.waypoints)
            elif e.formation:
                extra = f"  {e.formation} slot {e.slot}"
            elif e.task.pad:
                extra = f"  at {e.task.pad} to {e.task.target_level:.0%}"
            lines.append(f"        {e.id}: {e.type.thesis_name}{extra}")
    for tid, reason in p.pending:
        lines.append(f"Pending: {tid}: {reason}")
    for tid, note in p.warnings:
        lines.append(f"Note: {tid}: {note}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    try:
        snap = load_snapshot(args.snapshot, args.planner_config)
    except ConfigError as e:
        die(str(e))
    policy = args.policy or snap.config.policy
    result = plan(snap, policy)
    if args.json:
        print(json.dumps(result.to_dict(), indent=2))
    else:
        print(format_plan(result))
    return 0
