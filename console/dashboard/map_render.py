"""Top-down world map as Rich text, scaled to any cell size.

One terminal cell is about twice as tall as it is wide, so a row covers twice the metres
of a column. The view fits the world's named places, the humans, the drones and the
waypoints of every task, with a small margin (the world's bounds box is mostly empty).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from rich.style import Style
from rich.text import Text

from acw.geometry import Vec3
from acw.world import World
from console.dashboard.model import DashboardState

ASPECT = 2.0  # metres per row / metres per column

STYLES = {
    "route": Style(color="cyan", dim=True),
    "pad": Style(color="green"),
    "parking": Style(color="blue"),
    "tool": Style(color="yellow"),
    "tower": Style(color="white", bold=True),
    "waypoint": Style(color="cyan", bold=True),
    "imaged": Style(color="green", dim=True),
    "human": Style(color="magenta", bold=True),
    "drone": Style(color="black", bgcolor="bright_white", bold=True),
    "landed": Style(color="black", bgcolor="grey62"),
    "selected": Style(color="black", bgcolor="yellow", bold=True),
    "lost": Style(color="white", bgcolor="red", bold=True),
    "grid": Style(color="grey30"),
}
LEGEND = [("P", "pad"), ("S", "parking"), ("T", "tool"), ("#", "tower"), ("H", "human"), ("x", "waypoint"),
          ("o", "imaged")]


@dataclass(frozen=True)
class Projection:
    """World ENU metres → (column, row) of a width × height cell grid."""

    x0: float
    y1: float
    scale: float  # metres per column
    width: int
    height: int

    def cell(self, p: Vec3) -> tuple[int, int] | None:
        col = round((p[0] - self.x0) / self.scale)
        row = round((self.y1 - p[1]) / (self.scale * ASPECT))
        if 0 <= col < self.width and 0 <= row < self.height:
            return col, row
        return None


def fit(points: Iterable[Vec3], width: int, height: int, margin: float = 2.0) -> Projection:
    pts = list(points) or [(0.0, 0.0, 0.0)]
    xmin, xmax = min(p[0] for p in pts) - margin, max(p[0] for p in pts) + margin
    ymin, ymax = min(p[1] for p in pts) - margin, max(p[1] for p in pts) + margin
    width, height = max(width, 1), max(height, 1)
    scale = max((xmax - xmin) / max(width - 1, 1), (ymax - ymin) / (ASPECT * max(height - 1, 1)), 1e-6)
    # Centre the box in the grid.
    cx, cy = (xmin + xmax) / 2, (ymin + ymax) / 2
    x0 = cx - scale * (width - 1) / 2
    y1 = cy + scale * ASPECT * (height - 1) / 2
    return Projection(x0, y1, scale, width, height)


def short_id(agent_id: str) -> str:
    """uav_3 → 3; other ids keep their last 3 characters."""
    tail = agent_id.rsplit("_", 1)[-1]
    return tail if tail.isdigit() else agent_id[-3:]


def world_points(world: World, snap: DashboardState) -> list[Vec3]:
    pts: list[Vec3] = [*world.charging_pads.values(), *world.parking_stations.values(), *world.tool_stations.values()]
    pts += [t.position for t in world.towers.values()]
    pts += list(snap.humans.values()) or list(world.humans.values())
    pts += [a.position for a in snap.agents if a.position]
    for t in snap.tasks:
        if t.state not in ("succeeded", "cancelled", "failed"):
            pts += list(t.waypoints)
    return pts


def _line(a: tuple[int, int], b: tuple[int, int]) -> Iterable[tuple[int, int]]:
    (c0, r0), (c1, r1) = a, b
    n = max(abs(c1 - c0), abs(r1 - r0), 1)
    for i in range(1, n):
        yield round(c0 + (c1 - c0) * i / n), round(r0 + (r1 - r0) * i / n)


def _task_route(world: World, snap: DashboardState, task_id: str, held_tool: str) -> list[Vec3]:
    """Where a task takes its agent: the waypoints, or (tool station →) the human."""
    t = snap.task(task_id)
    if t is None:
        return []
    if t.waypoints:
        return list(t.open_waypoints)
    route: list[Vec3] = []
    tool = t.params.get("tool")
    if t.type == "deliver" and tool in world.tools and held_tool != tool:
        station = world.tools[tool].station
        if station in world.tool_stations:
            route.append(world.tool_stations[station])
    humans = dict(snap.humans) or dict(world.humans)
    if t.params.get("human") in humans:
        route.append(humans[t.params["human"]])
    if t.type == "recharge" and t.params.get("pad") in world.charging_pads:
        route.append(world.charging_pads[t.params["pad"]])
    return route


def render_map(world: World, snap: DashboardState, width: int, height: int, selected: str = "") -> Text:
    """The map as `height` lines of `width` cells."""
    width, height = max(width, 4), max(height, 2)
    proj = fit(world_points(world, snap), width, height)
    grid: list[list[tuple[str, Style]]] = [[(" ", Style())] * width for _ in range(height)]

    def put(p: Vec3 | tuple[int, int] | None, text: str, style: Style, *, cells: bool = False) -> None:
        if p is None:
            return
        cr = p if cells else proj.cell(p)  # type: ignore[arg-type]
        if cr is None:
            return
        col, row = cr  # type: ignore[misc]
        for i, ch in enumerate(text):
            if 0 <= col + i < width:
                grid[row][col + i] = (ch, style)

    # Origin cross for orientation.
    put((0.0, 0.0, 0.0), "+", STYLES["grid"])
    # Routes of the drones' current tasks, under everything else.
    for a in snap.agents:
        route = list(a.route)
        if not route and a.current:
            route = _task_route(world, snap, a.current, a.tool)
        if a.position and route:
            cells = [proj.cell(p) for p in [a.position, *route]]
            for c0, c1 in zip(cells, cells[1:]):
                if c0 and c1:
                    for cr in _line(c0, c1):
                        put(cr, "·", STYLES["route"], cells=True)
    for p in world.charging_pads.values():
        put(p, "P", STYLES["pad"])
    for p in world.parking_stations.values():
        put(p, "S", STYLES["parking"])
    for p in world.tool_stations.values():
        put(p, "T", STYLES["tool"])
    for t in world.towers.values():
        put(t.position, "#", STYLES["tower"])
    for task in snap.tasks:
        if task.state not in ("succeeded", "cancelled", "failed"):
            done = set(task.done)
            for w in task.waypoints:  # imaged ones drawn apart: nobody flies there again
                imaged = w in done
                put(w, "o" if imaged else "x", STYLES["imaged" if imaged else "waypoint"])
    humans = dict(snap.humans) or dict(world.humans)
    for hid, p in humans.items():
        put(p, "H" + short_id(hid), STYLES["human"])
    for a in snap.agents:
        style = (STYLES["selected"] if a.id == selected else STYLES["lost"] if not a.connected
                 else STYLES["landed"] if a.flight == "landed" else STYLES["drone"])
        put(a.position, short_id(a.id), style)
    text = Text()
    for r, row in enumerate(grid):
        for ch, st in row:
            text.append(ch, st)
        if r < height - 1:
            text.append("\n")
    return text


def legend() -> Text:
    t = Text()
    for sym, key in LEGEND:
        t.append(sym, STYLES[key])
        t.append(f" {key}  ")
    t.append("1", STYLES["drone"])
    t.append(" drone  ")
    t.append("·", STYLES["route"])
    t.append(" route")
    return t
