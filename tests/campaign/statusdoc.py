"""A whole status document (acw.status) for the observation tests: the given agents' and
tasks' fields over defaults, as the GCS would send it."""

from __future__ import annotations

from typing import Any


def status_document(agents: list[dict[str, Any]], tasks: list[dict[str, Any]], humans: dict[str, Any] | None = None,
                    policy: str = "default") -> dict[str, Any]:
    agent = {"type": "physical", "connected": False, "sysid": 1, "battery": None, "battery_enough": None,
             "queue": [], "queue_version": 0, "held_version": 0, "position": None, "landed_state": 0,
             "armed": False, "mode": None, "telemetry_age": None, "holding": "", "last_beacon_age": None,
             "drain_ratio": 1.0, "permission_waiting": "", "bt": {}}
    task = {"agents": [], "arrival": 0, "reason": "", "params": {}, "waypoints_done": 0}
    return {
        "gcs": {"policy": policy, "plan_version": 0, "mission_over": False, "time": 0.0, "replans": 0, "queues_sent": 0},
        "agents": [{**agent, **a} for a in agents], "tasks": [{**task, **t} for t in tasks], "pending": [],
        "humans": humans or {}, "permissions": [], "plan": {"time": None, "objective": None, "timeline": [], "pending": {}},
    }
