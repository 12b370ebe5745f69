"""Snapshot files (docs/planner.md): parsed data → `Snapshot`, every error naming file, key
and reason like the config files (acw.config.ConfigError). Pure: the caller reads the file
and loads the world it names."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from acw.config import ConfigError, PlannerConfig, _Reader
from acw.tasks import AcwType, Assignment, Task, TaskError, task_from_dict
from acw.world import World
from gcs.planner.model import AgentState, Snapshot

AGENT_KEYS = ["id", "type", "position", "battery", "battery_enough", "queue", "holding", "drain_ratio", "running", "pad"]
TOP_KEYS = ["world", "agents", "tasks", "humans"]


def snapshot_from_dict(data: Any, world: World, config: PlannerConfig | None = None,
                       source: str | Path = "<memory>") -> Snapshot:
    config = config or PlannerConfig()
    r = _Reader(source, data)
    r.mapping()
    r.no_extra(TOP_KEYS)
    humans = {}
    if "humans" in r.mapping():
        hr = r.child("humans")
        for name in hr.mapping():
            if name not in world.humans:
                raise hr.fail(f"unknown human {name!r} (known: {', '.join(sorted(world.humans))})", hr.sub(str(name)))
            humans[str(name)] = hr.child(name).vec3()
    run_world = World(**{**world.__dict__, "humans": {**world.humans, **humans}})
    tasks: list[Task] = []
    tr = r.child("tasks", [])
    if not isinstance(tr.data, list):
        raise tr.fail(f"expected a list of tasks, got {type(tr.data).__name__}")
    seen: set[str] = set()
    for i, item in enumerate(tr.data):
        key = f"tasks[{i}]"
        try:
            task = task_from_dict(item, run_world, max_monitor_number=config.max_monitor_number)
        except TaskError as e:
            raise ConfigError(source, key, str(e)) from None
        if task.id in seen:
            raise ConfigError(source, f"{key}.id", f"duplicate task id {task.id!r}")
        seen.add(task.id)
        tasks.append(task)
    by_id = {t.id: t for t in tasks}
    agents: list[AgentState] = []
    ar = r.child("agents", [])
    if not isinstance(ar.data, list):
        raise ar.fail(f"expected a list of agents, got {type(ar.data).__name__}")
    ids: set[str] = set()
    for i, item in enumerate(ar.data):
        a = _Reader(source, item, f"agents[{i}]")
        a.mapping()
        a.no_extra(AGENT_KEYS)
        aid = a.child("id", required=True).ident()
        if aid in ids:
            raise a.child("id").fail(f"duplicate agent id {aid!r}")
        ids.add(aid)
        tr_ = a.child("type", required=True)
        try:
            atype = AcwType.parse(tr_.text())
        except ValueError as e:
            raise tr_.fail(str(e)) from None
        pr = a.child("position", required=True)
        if isinstance(pr.data, str):
            try:
                position = world.place(pr.data)
            except KeyError:
                raise pr.fail(f"unknown place {pr.data!r} (a pad, station or human)") from None
        else:
            position = pr.vec3()
        battery = a.child("battery", 1.0).number(min=0, max=1)
        enough = a.child("battery_enough", True).boolean()
        holding = a.child("holding", "").data or ""
        if holding and holding not in world.tools:
            raise a.child("holding").fail(f"unknown tool {holding!r}")
        drain = a.child("drain_ratio", 1.0).number(min=0, strict_min=True)
        running = a.child("running", None).data
        if running is not None and not isinstance(running, str):
            raise a.child("running").fail(f"expected a task id, got {running!r}")
        pad = a.child("pad", "").data or ""
        if pad and pad not in world.charging_pads:
            raise a.child("pad").fail(f"unknown charging pad {pad!r}")
        queue = _queue(a.child("queue", []), by_id, run_world, config, aid)
        agents.append(AgentState(aid, atype, position, battery, enough, queue, str(holding), drain, running, str(pad)))
    return Snapshot(tuple(agents), tuple(tasks), world, config, humans or None)


def _queue(qr: _Reader, tasks: dict[str, Task], world: World, config: PlannerConfig, aid: str) -> tuple[Assignment, ...]:
    if not isinstance(qr.data, list):
        raise qr.fail(f"expected a list of task ids, got {type(qr.data).__name__}")
    out = []
    for j, item in enumerate(qr.data):
        er = _Reader(qr.file, item, f"{qr.key}[{j}]")
        if isinstance(item, str):
            if item not in tasks:
                raise er.fail(f"{item!r} is not one of the snapshot's tasks")
            out.append(Assignment(tasks[item], agents=(aid,)))
            continue
        m = er.mapping()
        extra = {k: m[k] for k in ("agents", "assigned_waypoints", "formation", "slot") if k in m}
        body = {k: v for k, v in m.items() if k not in extra}
        if set(body) == {"id"}:
            if body["id"] not in tasks:
                raise er.fail(f"{body['id']!r} is not one of the snapshot's tasks")
            task = tasks[body["id"]]
        else:
            try:
                task = task_from_dict(body, world, max_monitor_number=config.max_monitor_number, allow_recharge=True)
            except TaskError as e:
                raise er.fail(str(e)) from None
        agents = tuple(str(x) for x in extra.get("agents", [aid]))
        wps = tuple(_Reader(qr.file, w, f"{er.key}.assigned_waypoints").vec3() for w in extra.get("assigned_waypoints", []))
        slot = _Reader(qr.file, extra.get("slot", 0), f"{er.key}.slot").integer(min=0, max=64)
        out.append(Assignment(task, agents=agents, waypoints=wps, formation=str(extra.get("formation", "")), slot=slot))

    return tuple(out)
