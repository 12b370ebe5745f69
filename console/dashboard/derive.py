"""Event lines derived from consecutive snapshots, for GCS builds that send no event log.

In the thesis's console style, e.g. `[beaconCallback] New Agent connected: uav_1`; each line
is tagged with its agent and severity so the log's filters work on them too.
"""

from __future__ import annotations

from console.dashboard.model import DashboardState, EventView, Severity


class EventDeriver:
    """Compares each snapshot with the previous one and describes what changed."""

    def __init__(self) -> None:
        self.prev: DashboardState | None = None
        self.seq = 1_000_000_000  # far from the GCS's own event numbers

    def _ev(self, text: str, agent: str = "", severity: Severity = Severity.INFO, time: float | None = None) -> EventView:
        self.seq += 1
        return EventView(self.seq, text, severity, agent, time)

    def __call__(self, snap: DashboardState) -> list[EventView]:
        prev, self.prev = self.prev, snap
        if prev is None:
            return []
        t = snap.time
        out: list[EventView] = []
        before = {a.id: a for a in prev.agents}
        for a in snap.agents:
            b = before.get(a.id)
            if a.connected and not (b and b.connected):
                out.append(self._ev(f"[beaconCallback] New Agent connected: {a.id}", a.id, time=t))
            elif b and b.connected and not a.connected:
                out.append(self._ev(f"[agentLost] Connection lost with {a.id}", a.id, Severity.WARNING, t))
            if b and a.connected and b.battery_enough is not None and a.battery_enough != b.battery_enough:
                if a.battery_enough is False:
                    out.append(self._ev(f"[batteryCB] {a.id}: battery not enough", a.id, Severity.WARNING, t))
                elif a.battery_enough:
                    out.append(self._ev(f"[batteryCB] {a.id}: battery enough again", a.id, time=t))
            if b and a.queue != b.queue and a.connected:
                out.append(self._ev(f"[queue] {a.id}: {' '.join(a.queue) or '(empty)'}", a.id, time=t))
            if a.waiting_permission and not (b and b.waiting_permission):
                out.append(self._ev(f"[DeliverTool] {a.id} is waiting for the operator's permission (press g)",
                                    a.id, Severity.WARNING, t))
        old_tasks = {x.id: x for x in prev.tasks}
        for task in snap.tasks:
            o = old_tasks.get(task.id)
            if o is None:
                out.append(self._ev(f"[incomingTask] {task.id}: {task.type} {task.describe_params()} ({task.state})",
                                    time=t))
            elif o.state != task.state:
                sev = Severity.ERROR if task.state == "failed" else Severity.INFO
                agent = task.agents[0] if len(task.agents) == 1 else ""
                why = f" ({task.reason})" if task.reason else ""
                out.append(self._ev(f"[task] {task.id}: {o.state} → {task.state}{why}", agent, sev, t))
        if snap.plan_version is not None and prev.plan_version is not None and snap.plan_version != prev.plan_version:
            out.append(self._ev(f"[performTaskAllocation] plan v{snap.plan_version}", time=t, severity=Severity.DEBUG))
        if snap.mission_over and not prev.mission_over:
            out.append(self._ev("[missionOver] Mission over: every agent goes back to its station", severity=Severity.WARNING, time=t))
        return out
