"""Rendering and interaction with a fake source (no GCS): the widgets on real data structures."""

from __future__ import annotations

import asyncio
from dataclasses import replace

from fake_source import phase2_document, phase2_status
from rich.text import Text
from screen_text import screen_text

from acw import paths
from acw.config import load_world
from console.dashboard.actions import ACTIONS
from console.dashboard.bt_tree import parse_tree
from console.dashboard.commands import DashboardCommands
from console.dashboard.map_render import _task_route, fit, legend, render_map, world_points
from console.dashboard.model import DashboardState, NodeState
from console.dashboard.screens.confirm import Confirm
from console.dashboard.screens.help import HelpScreen
from console.dashboard.screens.task_form import TaskForm
from console.dashboard.widgets import BTView, FleetTable, GcsStatus, TasksTable

TREE = paths.ROOT / "onboard" / "trees" / "acw.xml"


async def wait_for(pilot, cond, timeout: float = 5.0) -> None:
    end = asyncio.get_running_loop().time() + timeout
    while not cond():
        if asyncio.get_running_loop().time() > end:
            raise AssertionError("condition not met in time")
        await pilot.pause(0.05)


def test_map_scales_to_any_size():
    world = load_world()
    snap = DashboardState.from_status(phase2_status())
    for w, h in [(20, 6), (56, 12), (118, 30)]:
        text = render_map(world, snap, w, h, selected="uav_1")
        lines = text.plain.split("\n")
        assert len(lines) == h and all(len(line) == w for line in lines)
        for sym in ("P", "T", "H", "1", "2"):
            assert sym in text.plain, (w, h, sym)
    big = render_map(world, snap, 118, 30).plain
    assert "H1" in big and "·" in big and "x" in big  # human ids, uav_1's route, waypoints


def test_map_draws_imaged_waypoints_apart_and_routes_to_the_open_ones():
    world = load_world()
    doc = phase2_document()
    inspect = replace(doc.tasks[0], params={"id": "task_1", "type": "inspect", "waypoints": [[0, 0, 2], [4, 0, 2]]},
                      done=((0.0, 0.0, 2.0),))
    snap = DashboardState.of(replace(doc, tasks=(inspect, *doc.tasks[1:])))
    assert snap.task("task_1").open_waypoints == ((4.0, 0.0, 2.0),)
    proj = fit(world_points(world, snap), 118, 30)
    lines = render_map(world, snap, 118, 30).plain.split("\n")
    at = lambda p: lines[proj.cell(p)[1]][proj.cell(p)[0]]  # noqa: E731
    assert at((0.0, 0.0, 2.0)) == "o" and at((4.0, 0.0, 2.0)) == "x"
    assert _task_route(world, snap, "task_1", "") == [(4.0, 0.0, 2.0)]
    assert "o imaged" in legend().plain


def test_bt_structure_from_xml():
    root = parse_tree(TREE)
    names = [n.name for n in root.walk()]
    for expected in ("MissionOver", "IsBatteryEnough", "GoNearWP", "TakeImage", "PickTool", "Recharge"):
        assert expected in names
    indexes = [n.index for n in root.walk() if n.index >= 0]
    assert indexes == list(range(len(indexes)))


def test_bt_indexes_match_the_onboard_loader():
    """The companion numbers nodes depth-first from uid 1 (Groot2); its state list index k is
    uid k+1, which is our index k."""
    import py_trees
    import pytest

    loader = pytest.importorskip("onboard.bt.loader")
    import xml.etree.ElementTree as ET

    model = {el.get("ID"): el.tag for m in ET.parse(TREE).getroot().iter("TreeNodesModel") for el in m}
    leaves = {i: (k, lambda name, attrs: py_trees.behaviours.Success(name)) for i, k in model.items()
              if k in ("Action", "Condition")}
    loaded = loader.load_tree(TREE, leaves)
    ours = [(n.index + 1, n.name) for n in parse_tree(TREE).walk() if n.index >= 0]
    assert ours == [(uid, name) for uid, _tag, name in loaded.structure()]


async def test_fleet_tasks_and_bt_fill(fake, make_app):
    app = make_app(fake)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.query_one(FleetTable).row_count == 5)
        fleet = app.query_one(FleetTable)
        assert fleet.get_row("uav_4")[2].plain.startswith("✗ LOST")
        assert "LOW" in fleet.get_row("uav_5")[3].plain
        tasks = app.query_one(TasksTable)
        assert tasks.row_count == 2
        assert tasks.get_row("task_2")[2].plain == "pending"
        assert "no Physical-ACW" in tasks.get_row("task_2")[8].plain
        # An inspection's progress; nothing for a delivery.
        assert tasks.get_cell("task_1", "done").plain == "██░░░ 1/2" and tasks.get_cell("task_2", "done").plain == ""
        bt = app.query_one(BTView)
        states = bt.states_by_name()
        assert states["GoNearWP"] is NodeState.RUNNING and states["MissionOver"] is NodeState.FAILURE
        label = next(n for n in _tree_nodes(bt.root) if n.data and n.data.name == "GoNearWP").label
        assert isinstance(label, Text) and any("dark_orange" in str(s.style) for s in label.spans)
        assert app.query_one(GcsStatus).connected is True


def _tree_nodes(node):
    yield node
    for c in node.children:
        yield from _tree_nodes(c)


async def test_compact_layout_at_80x24(fake, make_app):
    app = make_app(fake)
    async with app.run_test(size=(80, 24)) as pilot:
        await wait_for(pilot, lambda: app.query_one(FleetTable).row_count == 5)
        assert app.screen.has_class("-compact")
        await pilot.press("2")
        await pilot.pause(0.1)
        assert app.query_one("#map").display and not app.query_one("#tasks").display
        text = screen_text(app)
        assert "Map" in text and "uav_1" in text
        await pilot.press("3")
        await pilot.pause(0.1)
        assert "Behaviour tree" in screen_text(app)


async def test_form_validates_as_you_type_and_shows_answer(fake, make_app):
    app = make_app(fake)
    async with app.run_test(size=(100, 30)) as pilot:
        await wait_for(pilot, lambda: app.query_one(FleetTable).row_count == 5)
        await pilot.press("a")
        await wait_for(pilot, lambda: isinstance(app.screen, TaskForm))
        form = app.screen
        assert form.query_one("#id").value == "task_3"  # next free id
        wps = form.query_one("#waypoints")
        wps.value = "0,0,2; 99,0,"
        wps.focus()
        await pilot.pause(0.1)
        await pilot.press("end", "2")  # typed: the check follows every key
        await pilot.pause(0.1)
        assert "outside the world's bounds" in str(form.query_one("#check").render())
        assert wps.has_class("-invalid") and not form.query_one("#id").has_class("-invalid")
        await pilot.press("home", "right", "right", "right", "right", "right", "right", "right", "delete")
        await pilot.pause(0.1)
        assert wps.value == "0,0,2; 9,0,2"
        assert "✓" in str(form.query_one("#check").render())
        await pilot.press("ctrl+s")
        await wait_for(pilot, lambda: form.last_answer is not None)
        assert form.last_answer.result == "accepted"
        assert fake.sent[-1] == ("add_task", {"id": "task_3", "type": "inspect", "waypoints": [[0, 0, 2], [9, 0, 2]]})
        assert "ACCEPTED" in str(form.query_one("#answer").render())


async def test_mission_over_asks_first(fake, make_app):
    app = make_app(fake)
    async with app.run_test(size=(100, 30)) as pilot:
        await pilot.press("M")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm))
        await pilot.press("n")
        await pilot.pause(0.1)
        assert not any(w == "mission_over" for w, _ in fake.sent)
        await pilot.press("M")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm))
        await pilot.press("y")
        await wait_for(pilot, lambda: any(w == "mission_over" for w, _ in fake.sent))


async def test_gcs_lost_and_back_keeps_the_form(fake, make_app):
    app = make_app(fake)
    async with app.run_test(size=(100, 30)) as pilot:
        await wait_for(pilot, lambda: app.gcs_connected is True)
        await pilot.press("a")
        await wait_for(pilot, lambda: isinstance(app.screen, TaskForm))
        form = app.screen
        form.query_one("#id").value = "typed_by_hand"
        form.query_one("#waypoints").value = "1,2,3"
        fake.up = False
        await wait_for(pilot, lambda: app.gcs_connected is False)
        await wait_for(pilot, lambda: "GCS lost" in screen_text(app))
        await pilot.press("ctrl+s")
        await wait_for(pilot, lambda: form.last_answer is not None)
        assert form.last_answer.result == "timeout" and "kept" in form.last_answer.reason
        assert app.screen is form and form.query_one("#id").value == "typed_by_hand"
        fake.up = True
        await wait_for(pilot, lambda: app.gcs_connected is True)
        assert form.query_one("#waypoints").value == "1,2,3"
        # Closing and reopening the form keeps the draft too.
        await pilot.press("escape")
        await pilot.press("a")
        await wait_for(pilot, lambda: isinstance(app.screen, TaskForm))
        assert app.screen.query_one("#id").value == "typed_by_hand"


async def test_help_and_palette_list_every_action(fake, make_app):
    app = make_app(fake)
    async with app.run_test(size=(120, 40)) as pilot:
        await pilot.press("question_mark")
        await wait_for(pilot, lambda: isinstance(app.screen, HelpScreen))
        text = screen_text(app)
        for spec in ACTIONS:
            assert spec.title in text, spec.title
        await pilot.press("escape")
        provider = DashboardCommands(app.screen)
        titles = [hit.text async for hit in provider.discover()]
        assert titles == [s.title for s in ACTIONS]
        hits = [hit.text async for hit in provider.search("mission")]
        assert "Mission over" in hits


async def test_screenshot_120x40(fake, make_app, tmp_path):
    app = make_app(fake)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.query_one(FleetTable).row_count == 5)
        await pilot.pause(0.2)
        path = app.save_screenshot("dash.svg", str(tmp_path))
        svg = open(path).read()
    assert svg.startswith("<svg")
    for needle in ("Fleet", "Tasks", "Map", "Behaviour&#160;tree", "Events", "uav_1", "uav_5", "task_1", "GCS&#160;connected"):
        assert needle in svg, needle


async def test_palette_runs_actions(fake, make_app):
    app = make_app(fake)
    async with app.run_test(size=(100, 30)) as pilot:
        await wait_for(pilot, lambda: app.gcs_connected is True)
        await pilot.press("ctrl+p")
        await pilot.pause(0.3)
        await pilot.press(*"missi")
        await pilot.pause(0.5)
        await pilot.press("enter")
        await wait_for(pilot, lambda: isinstance(app.screen, Confirm))


async def test_event_filters_and_timeline(fake, make_app):
    from console.dashboard.model import EventView, Severity

    app = make_app(fake)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: len(app.events.events) >= 2)
        log = app.events
        log.add([EventView(10, "[x] uav_2 warn", Severity.WARNING, "uav_2"),
                 EventView(11, "[x] uav_3 error", Severity.ERROR, "uav_3")])
        shown = lambda: [e.text for e in log.events if log.passes(e)]  # noqa: E731
        await pilot.press("s", "s", "s")  # debug → info → warning → error
        await pilot.pause(0.1)
        assert log.min_severity is Severity.ERROR and shown() == ["[x] uav_3 error"]
        await pilot.press("s")  # back to debug
        app.selected_agent = "uav_2"
        await pilot.press("f")
        await pilot.pause(0.1)
        assert shown() == ["[x] uav_2 warn"]
        assert "agent uav_2" in str(log.border_subtitle)
        await pilot.press("f")
        assert len(shown()) == 4
        # The plan's timeline: in the tasks table, and one bar per agent below it.
        assert str(app.tasks.get_cell("task_1", "eta")) == "0s→40s"
        bars = app.timeline.render().plain.splitlines()
        assert bars[0].startswith("uav_1") and "task_1" in bars[0] and "recharge" in bars[0]
        assert len(bars) == 6 and bars[-1].strip().endswith("90 s")


async def test_change_task_prefills_the_form(fake, make_app):
    app = make_app(fake)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.tasks.row_count == 2)
        app.tasks.focus()
        app.tasks.move_cursor(row=app.tasks.get_row_index("task_2"))
        await pilot.press("e")
        await wait_for(pilot, lambda: isinstance(app.screen, TaskForm))
        form = app.screen
        assert form.fields()["type"] == "deliver" and form.fields()["tool"] == "hammer"
        assert form.query_one("#id").value == "task_2"
        await pilot.press("ctrl+s")
        await wait_for(pilot, lambda: form.last_answer is not None)
        assert fake.sent[-1] == ("add_task", {"id": "task_2", "type": "deliver", "tool": "hammer",
                                              "human": "human_target_1"})


async def test_unreadable_status_does_not_stop_the_app(fake, make_app):
    app = make_app(fake)
    async with app.run_test(size=(100, 30)) as pilot:
        await wait_for(pilot, lambda: app.fleet.row_count == 5)
        fake.data = dict(fake.data, agents=[{"type": "safety"}])  # no id
        await wait_for(pilot, lambda: any("cannot show" in e.text for e in app.events.events))
        fake.data = phase2_status()
        polls = app.polls
        await wait_for(pilot, lambda: app.polls > polls + 2)
        assert app.is_running and app.fleet.row_count == 5


async def test_mouse_selects_an_agent(fake, make_app):
    app = make_app(fake)
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.fleet.row_count == 5)
        await pilot.click(FleetTable, offset=(4, 3))  # border, header, uav_1, uav_2
        await wait_for(pilot, lambda: app.selected_agent == "uav_2")
        await wait_for(pilot, lambda: app.bt.agent_id == "uav_2" and app.map.selected == "uav_2")


async def test_form_fits_80x24(fake, make_app):
    app = make_app(fake)
    async with app.run_test(size=(80, 24)) as pilot:
        await pilot.press("a")
        await wait_for(pilot, lambda: isinstance(app.screen, TaskForm))
        form = app.screen
        for ttype in ("inspect", "monitor", "deliver"):
            form.query_one("#type").value = ttype
            await pilot.pause(0.1)
            for wid in ("#send", "#check", "#id"):
                r = form.query_one(wid).region
                assert r.width > 0 and 0 <= r.y and r.y + r.height <= 24, (ttype, wid, r)


async def test_fleet_warns_of_a_companion_that_cannot_fly_its_autopilot(make_app):
    """The beacon's autopilot link (status document `autopilot_link`) in the fleet's Link cell."""
    from fake_source import FakeSource

    status = phase2_status()
    by_id = {a["id"]: a for a in status["agents"]}
    by_id["uav_1"]["autopilot_link"] = "telemetry_frozen"
    by_id["uav_2"]["autopilot_link"] = "lost"
    by_id["uav_4"]["autopilot_link"] = "failed"  # not connected: its last word is not news
    app = make_app(FakeSource(status))
    async with app.run_test(size=(120, 40)) as pilot:
        await wait_for(pilot, lambda: app.query_one(FleetTable).row_count == 5)
        fleet = app.query_one(FleetTable)
        assert "⚠ AP FROZEN" in fleet.get_row("uav_1")[2].plain
        assert "⚠ AP LOST" in fleet.get_row("uav_2")[2].plain
        assert "⚠" not in fleet.get_row("uav_3")[2].plain and "⚠" not in fleet.get_row("uav_4")[2].plain
        assert "red" in str(fleet.get_row("uav_1")[0].style)
