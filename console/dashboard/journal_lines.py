"""The GCS's journal records (docs/gcs.md) as thesis-style event lines."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from console.dashboard.model import EventView, Severity

Rec = Mapping[str, Any]


def _q(r: Rec) -> str:
    return " ".join(r.get("queue", []) or []) or "(empty)"


# event name → (severity, line, agent key)
FORMATS: dict[str, tuple[Severity, Callable[[Rec], str], str]] = {
    "gcs_started": (Severity.INFO, lambda r: f"[Planner] Initialization complete (policy {r.get('policy')}, "
                                             f"recovered: {', '.join(r.get('recovered', [])) or 'none'})", ""),
    "listening": (Severity.DEBUG, lambda r: f"[Planner] listening on port {r.get('port')}", ""),
    "agent_connected": (Severity.INFO, lambda r: f"[beaconCallback] New Agent connected: {r.get('id')}", "id"),
    "agent_lost": (Severity.WARNING, lambda r: f"[checkBeacons] Agent {r.get('id')} lost: no beacon", "id"),
    "agent_restarted": (Severity.WARNING, lambda r: f"[beaconCallback] Agent {r.get('id')} restarted", "id"),
    "agent_id_conflict": (Severity.ERROR, lambda r: f"[beaconCallback] Agent id {r.get('id')} claimed by sysid "
                                                   f"{r.get('sysid')} (owner {r.get('owner')})", "id"),
    "battery_enough": (Severity.INFO, lambda r: f"[batteryEnoughCB] {r.get('id')}: battery "
                                                f"{'enough' if r.get('enough') else 'NOT enough'}", "id"),
    "task_received": (Severity.INFO, lambda r: f"[incomingTask] Received a New Task: {_task(r.get('task', {}))}", ""),
    "task_rejected": (Severity.ERROR, lambda r: f"[incomingTask] {r.get('id')} rejected: {r.get('reason', '')}", ""),
    "task_cancelled": (Severity.INFO, lambda r: f"[incomingTask] {r.get('id')} cancelled", ""),
    "cancel_rejected": (Severity.ERROR, lambda r: f"[incomingTask] cancel {r.get('id')} rejected: {r.get('reason')}", ""),
    "plan": (Severity.INFO, lambda r: f"[performTaskAllocation] plan v{r.get('version')} "
                                      f"({', '.join(r.get('reasons', []))}); changed: "
                                      f"{', '.join(r.get('changed', [])) or 'nothing'}", ""),
    "queue_sent": (Severity.DEBUG, lambda r: f"[sendQueue] {r.get('id')} v{r.get('version')}: {_q(r)}", "id"),
    "queue_held": (Severity.DEBUG, lambda r: f"[sendQueue] {r.get('id')} holds v{r.get('version')}", "id"),
    "queue_failed": (Severity.WARNING, lambda r: f"[sendQueue] {r.get('id')} v{r.get('version')} failed: "
                                                 f"{r.get('error')}", "id"),
    "task_result": (Severity.DEBUG, lambda r: f"[taskResultCB] ({r.get('agent')}) {r.get('id')}: "
                                              f"{r.get('outcome')}", "agent"),
    "task_progress": (Severity.DEBUG, lambda r: f"[taskResultCB] ({r.get('agent')}) {r.get('id')}: "
                                                f"{r.get('remaining')} waypoints left", "agent"),
    "task_succeeded": (Severity.INFO, lambda r: f"[taskResultCB] ({r.get('agent')}) {r.get('id')} SUCCEEDED"
                                                f"{' by its images' if r.get('by') == 'images' else ''}. "
                                                "Reallocating just in case...", "agent"),
    "task_failed": (Severity.WARNING, lambda r: f"[taskResultCB] ({r.get('agent')}) {r.get('id')} FAILED"
                                                f"{': ' + str(r['cause']) if r.get('cause') else ''}", "agent"),
    "task_halted": (Severity.INFO, lambda r: f"[taskResultCB] ({r.get('agent')}) {r.get('id')} halted "
                                             f"({r.get('cause')})", "agent"),
    "image": (Severity.INFO, lambda r: f"[imageCB] ({r.get('agent')}) {r.get('task')}: waypoint "
                                       f"({', '.join(f'{c:g}' for c in r.get('waypoint', []))}) imaged, "
                                       f"{r.get('done')}/{r.get('done', 0) + r.get('remaining', 0)}"
                                       f"{' (again)' if r.get('new') is False else ''}", "agent"),
    "image_ignored": (Severity.WARNING, lambda r: f"[imageCB] ({r.get('agent')}) image of {r.get('task')} "
                                                  f"ignored: {r.get('reason')}", "agent"),
    "task_result_ignored": (Severity.DEBUG, lambda r: f"[taskResultCB] ({r.get('agent')}) {r.get('id')} ignored: "
                                                      f"{r.get('reason')}", "agent"),
    "permission_requested": (Severity.WARNING, lambda r: f"[DeliverTool] {r.get('agent')} waits for permission to "
                                                         f"hand over {r.get('id')} (press g)", "agent"),
    "permission_granted": (Severity.INFO, lambda r: f"[DeliverTool] permission granted to {r.get('agent')} for "
                                                    f"{r.get('id')}{' (auto)' if r.get('auto') else ''}", "agent"),
    "permission_refused": (Severity.WARNING, lambda r: f"[DeliverTool] permission for {r.get('agent')} refused: "
                           f"{r.get('reason', '')}", "agent"),
    "autopilot_link_failed": (Severity.ERROR, lambda r: f"[beaconCallback] {r.get('id')}: autopilot link "
                              f"{r.get('state')}", "id"),
    "autopilot_link_recovered": (Severity.INFO, lambda r: f"[beaconCallback] {r.get('id')}: autopilot link ok "
                                 f"again (was {r.get('was')})", "id"),
    "human_moved": (Severity.INFO, lambda r: f"[humanTracker] {r.get('id')} moved to "
                                             f"{', '.join(f'{c:g}' for c in r.get('position', []))}", ""),
    "energy_infeasible": (Severity.WARNING, lambda r: f"[energy] {r.get('id')} drains {r.get('drain_ratio')}× the "
                                                      "model: its queue is no longer feasible", "id"),
    "mission_over": (Severity.WARNING, lambda r: "[missionOver] Mission over: every agent goes back to its station",
                     ""),
    "gcs_exit": (Severity.WARNING, lambda r: f"[Planner] exit {r.get('code')}", ""),
    "handler_error": (Severity.ERROR, lambda r: f"[Planner] error handling {r.get('message', '')}", ""),
    "replan_error": (Severity.ERROR, lambda r: f"[performTaskAllocation] replan failed: {r.get('error', '')}", ""),
}

_SKIP = {"seq", "wall", "sim", "t", "event"}


def _task(t: Mapping[str, Any]) -> str:
    if not isinstance(t, Mapping):
        return str(t)
    if t.get("type") == "inspect":
        return f"{t.get('id')}: Inspect {len(t.get('waypoints', []))} waypoints"
    if t.get("type") == "monitor":
        return f"{t.get('id')}: Monitor ({t.get('distance')}, {t.get('number')}) {t.get('human')}"
    if t.get("type") == "deliver":
        return f"{t.get('id')}: Deliver {t.get('tool')} -> {t.get('human')}"
    return f"{t.get('id')}: {t.get('type')}"


def journal_event(rec: Rec) -> EventView:
    """One journal record as an event line, tagged with its agent and severity."""
    name = str(rec.get("event", "?"))
    seq = int(rec.get("seq", 0) or 0)
    time = rec.get("t")  # sim seconds (docs/gcs.md, "Journal")
    if name in FORMATS:
        sev, line, agent_key = FORMATS[name]
        try:
            text = line(rec)
        except Exception:
            text = f"[{name}]"
        agent = str(rec.get(agent_key, "") or "") if agent_key else ""
    else:
        sev, agent = Severity.INFO, str(rec.get("agent", "") or "")
        text = f"[{name}] " + " ".join(f"{k}={v}" for k, v in rec.items() if k not in _SKIP)
    if name == "battery_enough" and not rec.get("enough"):
        sev = Severity.WARNING
    if name == "image_ignored" and str(rec.get("reason", "")).startswith("the task already"):
        sev = Severity.INFO  # the usual race: the inspector's result came before its last image
    return EventView(seq, text, sev, agent, float(time) if isinstance(time, (int, float)) else None)
