"""The fleet: one row per agent, lost and low-battery agents and companions that cannot fly their
autopilot (the beacon's autopilot link: telemetry frozen, lost, failed) standing out."""

from __future__ import annotations

import time
from dataclasses import replace

from rich.text import Text
from textual.coordinate import Coordinate
from textual.widgets import DataTable

from console.dashboard import fmt
from console.dashboard.model import DashboardState

COLUMNS = [("id", "Agent"), ("type", "Type"), ("link", "Link"), ("battery", "Battery"), ("task", "Task"),
           ("queue", "Queue"), ("flight", "Flight"), ("position", "Position")]


class FleetTable(DataTable):
    """Every agent the GCS knows, with link, battery, flight state, position and queue."""

    BORDER_TITLE = "Fleet"

    def __init__(self, **kwargs) -> None:
        super().__init__(cursor_type="row", zebra_stripes=True, **kwargs)
        self._heard: dict[str, float] = {}  # agent → wall time of its last beacon we know of

    def on_mount(self) -> None:
        for key, label in COLUMNS:
            self.add_column(label, key=key)

    @property
    def selected_agent(self) -> str:
        if not self.row_count:
            return ""
        row_key, _ = self.coordinate_to_cell_key(Coordinate(self.cursor_row, 0))
        return str(row_key.value or "")

    def show(self, snap: DashboardState, cut: set[str] | frozenset[str] = frozenset()) -> None:
        """Show a snapshot; `cut` are the vehicles whose links the operator cut (simulation)."""
        ids = [a.id for a in snap.agents]
        present = {str(k.value) for k in self.rows}
        for gone in present - set(ids):
            self.remove_row(gone)
        now = time.monotonic()
        for a in snap.agents:
            if a.connected:
                self._heard[a.id] = now - (a.since_beacon or 0.0)
            elif a.since_beacon is None and a.id in self._heard:
                a = replace(a, since_beacon=now - self._heard[a.id])  # the GCS forgot it; we did not
            name = Text(a.id, style="bold red" if not a.connected or a.autopilot_warning
                        else "bold yellow" if a.low_battery else "bold")
            if a.waiting_permission:
                name.append(" ✋", style="bold magenta")
            link = fmt.link(a, a.id in cut)
            if a.autopilot_warning:  # the companion is heard, but cannot fly its vehicle
                link.append(f" ⚠ {a.autopilot_warning}", style="bold white on red")
            cells = {
                "id": name,
                "type": a.type,
                "link": link,
                "battery": fmt.battery(a),
                "flight": fmt.flight(a),
                "position": fmt.position(a.position),
                "task": Text(a.current or "idle", style="bold" if a.current else "dim"),
                "queue": " ".join(a.queue[1:]) if a.queue else "",
            }
            if a.id in present:
                for key, value in cells.items():
                    self.update_cell(a.id, key, value, update_width=True)
            else:
                self.add_row(*[cells[k] for k, _ in COLUMNS], key=a.id)
        self.border_subtitle = f"{sum(a.connected for a in snap.agents)}/{len(snap.agents)} connected"
