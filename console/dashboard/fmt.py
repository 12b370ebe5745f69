"""Small text formatters shared by the widgets."""

from __future__ import annotations

from rich.text import Text

from acw.geometry import Vec3
from console.dashboard.model import DashboardAgent, NodeState

STATE_STYLES = {
    "pending": "yellow",
    "assigned": "cyan",
    "running": "bold dark_orange",
    "succeeded": "green",
    "failed": "bold red",
    "cancelled": "grey50",
}
# Groot's colours (thesis §5.1): green success, red failure, orange running, white idle.
NODE_STYLES = {
    NodeState.SUCCESS: "bold green",
    NodeState.FAILURE: "bold red",
    NodeState.RUNNING: "bold dark_orange",
    NodeState.IDLE: "white",
}


def age(seconds: float | None) -> str:
    if seconds is None:
        return "–"
    if seconds < 60:
        return f"{seconds:.0f}s"
    if seconds < 3600:
        return f"{seconds / 60:.0f}m"
    return f"{seconds / 3600:.0f}h"


def position(p: Vec3 | None) -> str:
    if p is None:
        return "–"
    x, y, z = (round(c, 1) + 0.0 for c in p)  # no "-0.0"
    return f"{x:5.1f},{y:5.1f},{z:4.1f}"


def link(a: DashboardAgent, cut: bool = False) -> Text:
    if a.connected:
        t = Text(f"● {age(a.since_beacon)}", style="green")
    elif a.since_beacon is None and a.battery is None:
        t = Text("○ not yet", style="dim")  # in the fleet file, never heard
    else:
        t = Text(f"✗ LOST {age(a.since_beacon)}", style="bold white on red")
    if a.telemetry_age is not None and a.telemetry_age > 3:
        t.append(f" ap {age(a.telemetry_age)}", style="bold yellow")
    if cut:
        t.append(" ✂cut", style="bold white on dark_red")
    return t


def battery(a: DashboardAgent) -> Text:
    pct = "–" if a.battery is None else f"{a.battery * 100:3.0f}%"
    enough = {True: " ok", False: " LOW", None: ""}[a.battery_enough]
    style = "bold white on dark_red" if a.low_battery else "green" if a.battery_enough else ""
    return Text(pct + enough, style=style)


def flight(a: DashboardAgent) -> str:
    parts = [a.flight or "?"]
    if a.mode:
        parts.append(a.mode)
    if a.armed and a.flight in ("landed", "on ground", ""):
        parts.append("armed")
    return " ".join(parts)


def task_state(state: str) -> Text:
    return Text(state, style=STATE_STYLES.get(state, ""))


def progress(done: int, total: int, cells: int = 5) -> Text:
    """An inspection's waypoints imaged: a small bar and the count, "██░░░ 2/5"; "" without waypoints."""
    if total <= 0:
        return Text("")
    full = min(cells, cells * done // total)  # full only when every waypoint is done
    t = Text("█" * full, style="green")
    t.append("░" * (cells - full), style="grey50")
    t.append(f" {done}/{total}", style="bold green" if done >= total else "")
    return t


def seconds(s: float | None) -> str:
    if s is None:
        return "–"
    return f"{s:.0f}s" if s < 120 else f"{s / 60:.1f}m"
