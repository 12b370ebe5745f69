"""One line at the top: GCS connected or lost, plan version, mission state."""

from __future__ import annotations

from rich.text import Text
from textual.reactive import reactive
from textual.widgets import Static


class GcsStatus(Static):
    """Shows "GCS lost — reconnecting" in red while the GCS does not answer."""

    connected: reactive[bool | None] = reactive(None)
    detail: reactive[str] = reactive("")

    def watch_connected(self, connected: bool | None) -> None:
        self.set_class(connected is False, "-lost")
        self.set_class(bool(connected), "-ok")
        self._draw()

    def watch_detail(self) -> None:
        self._draw()

    def _draw(self) -> None:
        if self.connected is None:
            t = Text("◌ connecting to GCS…", style="bold")
        elif self.connected:
            t = Text("● GCS connected", style="bold")
        else:
            t = Text("✗ GCS lost — reconnecting…", style="bold")
        if self.detail:
            t.append("   " + self.detail)
        self.update(t)
