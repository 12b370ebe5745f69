"""The tasks: type, parameters, state (with why it is pending), inspection progress, priority,
agents, timeline."""

from __future__ import annotations

from rich.text import Text
from textual.coordinate import Coordinate
from textual.widget import Widget
from textual.widgets import DataTable

from console.dashboard import fmt
from console.dashboard.model import DashboardState

COLUMNS = [("id", "Task"), ("type", "Type"), ("state", "State"), ("done", "Done"), ("agents", "Agents"),
           ("eta", "Timeline"), ("prio", "Pri"), ("params", "Parameters"), ("why", "Why")]
_ORDER = {"running": 0, "assigned": 1, "pending": 2, "failed": 3, "succeeded": 4, "cancelled": 5}


class TasksTable(DataTable):
    """Every task of the GCS, open ones first."""


    def __init__(self, **kwargs) -> None:
        super().__init__(cursor_type="row", zebra_stripes=True, **kwargs)
        self._shown: list[tuple] = []

    def on_mount(self) -> None:
        for key, label in COLUMNS:
            self.add_column(label, key=key)

    @property
    def selected_task(self) -> str:
        if not self.row_count:
            return ""
        row_key, _ = self.coordinate_to_cell_key(Coordinate(self.cursor_row, 0))
        return str(row_key.value or "")

    def show(self, snap: DashboardState) -> None:
        tasks = sorted(snap.tasks, key=lambda t: (_ORDER.get(t.state, 9), -(t.priority or 0)))
        rows = []
        for t in tasks:
            eta = "" if t.start is None and t.end is None else f"{fmt.seconds(t.start)}→{fmt.seconds(t.end)}"
            rows.append((t.id, (
                Text(t.id, style="bold"),
                t.type,
                fmt.task_state(t.state),
                fmt.progress(t.waypoints_done, t.waypoints_total),
                " ".join(t.agents),
                eta,
                str(t.priority) if t.priority is not None else "",
                t.describe_params(),
                Text(t.reason if t.state in ("pending", "failed", "cancelled") else "", style="italic"),
            )))
        plain = [(k, tuple(str(c) for c in cells)) for k, cells in rows]
        if plain == self._shown:
            return
        self._shown = plain
        selected = self.selected_task
        self.clear()
        for key, cells in rows:
            self.add_row(*cells, key=key)
        if selected and selected in {k for k, _ in rows}:
            self.move_cursor(row=self.get_row_index(selected))
        open_ = sum(t.state in ("pending", "assigned", "running") for t in tasks)
        if isinstance(self.parent, Widget):  # the bordered container around the table
            self.parent.border_subtitle = f"{open_} open / {len(tasks)}"
