"""The GCS's event lines, filterable by agent and minimum severity."""

from __future__ import annotations

from rich.text import Text
from textual.widgets import RichLog

from console.dashboard.model import EventView, Severity

SEVERITY_STYLES = {Severity.DEBUG: "dim", Severity.INFO: "", Severity.WARNING: "yellow", Severity.ERROR: "bold red"}


class EventLog(RichLog):
    """Keeps every event; shows those passing the filters."""

    BORDER_TITLE = "Events"

    def __init__(self, max_events: int = 5000, **kwargs) -> None:
        super().__init__(wrap=True, markup=False, highlight=False, max_lines=max_events, **kwargs)
        self.events: list[EventView] = []
        self._seen: set[tuple[int, str]] = set()
        self.min_severity = Severity.DEBUG
        self.agent_filter = ""
        self.max_events = max_events

    def passes(self, e: EventView) -> bool:
        if e.severity.rank < self.min_severity.rank:
            return False
        return not self.agent_filter or e.agent == self.agent_filter or self.agent_filter in e.text

    def add(self, events: list[EventView] | tuple[EventView, ...]) -> None:
        for e in events:
            key = (e.seq, e.text)
            if key in self._seen:
                continue
            self._seen.add(key)
            self.events.append(e)
            if self.passes(e):
                self.write(self._line(e))
        if len(self.events) > self.max_events:
            drop = self.events[: len(self.events) - self.max_events]
            self.events = self.events[len(drop):]
            self._seen -= {(e.seq, e.text) for e in drop}

    def note(self, text: str, severity: Severity = Severity.INFO) -> None:
        """A line from the dashboard itself (not the GCS)."""
        self.add([EventView(-len(self.events) - 1, f"[dashboard] {text}", severity)])

    def set_filters(self, *, min_severity: Severity | None = None, agent: str | None = None) -> None:
        if min_severity is not None:
            self.min_severity = min_severity
        if agent is not None:
            self.agent_filter = agent
        self.clear()
        for e in self.events:
            if self.passes(e):
                self.write(self._line(e))
        parts = [f"≥{self.min_severity.value}"] + ([f"agent {self.agent_filter}"] if self.agent_filter else [])
        self.border_subtitle = " · ".join(parts)

    @staticmethod
    def _line(e: EventView) -> Text:
        t = Text()
        if e.time is not None:
            t.append(f"{e.time:7.1f} ", style="dim")
        t.append(e.text, style=SEVERITY_STYLES[e.severity])
        return t
