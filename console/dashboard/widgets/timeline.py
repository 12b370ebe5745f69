"""The plan's estimated timeline: one bar per agent, one block per queued task."""

from __future__ import annotations

from rich.style import Style
from rich.text import Text
from textual.widget import Widget

from console.dashboard.model import DashboardState, TimelineBar

TYPE_STYLES = {
    "deliver": Style(color="black", bgcolor="magenta"),
    "inspect": Style(color="black", bgcolor="cyan"),
    "monitor": Style(color="black", bgcolor="green"),
    "recharge": Style(color="black", bgcolor="yellow"),
}
MAX_SPAN = 600.0  # sim seconds shown at most (monitoring is budgeted to a horizon)


def render_timeline(snap: DashboardState, width: int) -> Text:
    """`uav_1 ▕task_1····recharge▏` lines, a time scale on the last one."""
    agents = [a.id for a in snap.agents]
    label_w = max((len(a) for a in agents), default=5) + 1
    bar_w = max(width - label_w - 1, 8)
    span = min(max((s.finish for s in snap.timeline), default=0.0), MAX_SPAN) or 60.0
    text = Text(no_wrap=True, overflow="crop")
    for aid in agents:
        steps = [s for s in snap.timeline if s.agent == aid]
        text.append(aid.ljust(label_w), style="bold")
        text.append_text(_bar(steps, span, bar_w))
        text.append("\n")
    scale = f"0 s{'':{max(bar_w - 10, 1)}}{span:.0f} s"
    text.append(" " * label_w + scale[:bar_w], style="dim")
    return text


def _bar(steps: list[TimelineBar], span: float, width: int) -> Text:
    cells: list[tuple[str, Style]] = [("·", Style(color="grey37"))] * width
    for s in steps:
        c0 = int(min(s.start, span) / span * width)
        c1 = max(int(min(s.finish, span) / span * width), c0 + 1)
        style = TYPE_STYLES.get(s.type, Style(reverse=True))
        name = s.task[: c1 - c0]
        for i in range(c0, min(c1, width)):
            k = i - c0
            cells[i] = (name[k] if k < len(name) else " ", style)
    out = Text()
    for ch, st in cells:
        out.append(ch, st)
    return out


class Timeline(Widget):
    """Below the tasks table: what each agent is planned to do, and until when."""

    DEFAULT_CSS = "Timeline { height: auto; }"

    def __init__(self, **kwargs) -> None:
        super().__init__(**kwargs)
        self.snapshot = DashboardState()

    def show(self, snap: DashboardState) -> None:
        resize = len(snap.agents) != len(self.snapshot.agents)
        self.snapshot = snap
        self.refresh(layout=resize)

    def get_content_height(self, container, viewport, width: int) -> int:
        return len(self.snapshot.agents) + 1

    def render(self) -> Text:
        return render_timeline(self.snapshot, self.content_size.width)
