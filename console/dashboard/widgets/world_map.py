"""The top-down world map, redrawn to the widget's size."""

from __future__ import annotations

from rich.text import Text
from textual.reactive import reactive
from textual.widget import Widget

from acw.world import World
from console.dashboard.map_render import render_map
from console.dashboard.model import DashboardState


class WorldMap(Widget):
    """Pads, stations, tower, humans, waypoints, and the drones with their routes."""

    BORDER_TITLE = "Map"
    selected: reactive[str] = reactive("")

    def __init__(self, world: World, **kwargs) -> None:
        super().__init__(**kwargs)
        self.world = world
        self.snapshot = DashboardState()

    def show(self, snap: DashboardState) -> None:
        self.snapshot = snap
        self.refresh()

    def render(self) -> Text:
        return render_map(self.world, self.snapshot, self.content_size.width, self.content_size.height, self.selected)
