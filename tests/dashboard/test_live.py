"""The dashboard against a real run: stub, GCS and five companions as processes, real UDP,
signed MAVLink, driven through the app with Textual's Pilot."""

from __future__ import annotations

import asyncio

import pytest
from screen_text import screen_text
from system import System

from acw.config import load_fleet, load_world, with_port_offset
from acw.link.keys import load_key
from console.dashboard.app import DashboardApp
from console.dashboard.gcs_source import GcsSource
from console.dashboard.model import NodeState
from console.dashboard.screens.confirm import Confirm
from console.dashboard.screens.prompt import SetBattery
from console.dashboard.screens.task_form import TaskForm
from console.dashboard.sim import StubSimControls
from console.dashboard.widgets import BTView

pytestmark = pytest.mark.timeout(240)


@pytest.fixture(scope="module")
def system(tmp_path_factory):
    from tests.conftest import allocate_port_offset

    world = load_world()
    fleet = with_port_offset(load_fleet(world=world), allocate_port_offset())
    s = System(tmp_path_factory.mktemp("dash-run"), fleet).start()
    try:
        s.wait_connected(5)
        yield s
    finally:
        s.stop()


def make_app(system: System) -> DashboardApp:
    source = GcsSource("127.0.0.1", system.gcs_port, key=system.key_file, timeout=1.5)
    sim = StubSimControls(system.fleet, key=load_key(system.key_file))
    return DashboardApp(source, load_world(), sim=sim, poll_interval=0.3, timeout=1.5)


SLACK = 2.0  # other test suites share the machine's two cores: be patient, not flaky


async def until(pilot, cond, timeout: float = 20.0, what: str = "condition") -> None:
    loop = asyncio.get_running_loop()
    timeout *= SLACK
    end = loop.time() + timeout
    while not cond():
        if loop.time() > end:
            raise AssertionError(f"{what} not met within {timeout} s")
        await pilot.pause(0.1)


async def open_form(pilot, app) -> TaskForm:
    await pilot.press("a")
    await until(pilot, lambda: isinstance(app.screen, TaskForm), 5, "task form open")
    return app.screen  # type: ignore[return-value]


def select_agent(app: DashboardApp, agent: str) -> None:
    app.fleet.move_cursor(row=app.fleet.get_row_index(agent))


async def test_fleet_fills_with_five_agents(system):
    app = make_app(system)
    async with app.run_test(size=(120, 40)) as pilot:
        await until(pilot, lambda: app.fleet.row_count == 5 and all(
            a.connected and a.battery is not None and a.position is not None for a in app.snapshot.agents),
            what="five connected agents with telemetry")
        assert {a.id for a in app.snapshot.agents} == {"uav_1", "uav_2", "uav_3", "uav_4", "uav_5"}
        assert [str(app.fleet.get_row(a)[1]) for a in ("uav_1", "uav_2", "uav_3")] == ["physical", "inspection", "safety"]
        assert "● GCS connected" in screen_text(app)
        await until(pilot, lambda: any("New Agent connected" in e.text for e in app.events.events), 10,
                    "the GCS's journal lines")


async def test_task_through_form_is_assigned_and_bt_changes(system, tmp_path):
    app = make_app(system)
    async with app.run_test(size=(120, 40)) as pilot:
        await until(pilot, lambda: app.fleet.row_count == 5, what="fleet")
        before = {a.id: dict(a.bt) for a in app.snapshot.agents}
        form = await open_form(pilot, app)
        form.query_one("#id").value = "dash_inspect"
        form.query_one("#waypoints").focus()
        await pilot.press(*"-4,4,3; 4,4,3")
        await until(pilot, lambda: "✓" in str(form.query_one("#check").render()), 5, "valid locally")
        await pilot.press("enter")
        await until(pilot, lambda: form.last_answer is not None, 10, "the GCS's answer")
        assert form.last_answer.result == "accepted", form.last_answer
        assert "ACCEPTED" in str(form.query_one("#answer").render())
        await pilot.press("escape")
        await until(pilot, lambda: (t := app.snapshot.task("dash_inspect")) is not None and bool(t.agents)
                    and t.state in ("assigned", "running"), what="task assigned")
        agent = app.snapshot.task("dash_inspect").agents[0]
        # The map's route is the agent's own share of the waypoints, from the saved plan.
        await until(pilot, lambda: len(app.snapshot.agent(agent).route) > 0, 10, "route from the plan")
        assert set(app.snapshot.agent(agent).route) <= {(-4.0, 4.0, 3.0), (4.0, 4.0, 3.0)}
        row = app.tasks.get_row("dash_inspect")
        assert agent in str(row[4]) and str(row[2]) in ("assigned", "running")
        assert str(row[3]).endswith("/2")  # its progress: waypoints imaged of 2
        await until(pilot, lambda: any(s.task == "dash_inspect" for s in app.snapshot.timeline), 10, "timeline")
        # The BT of the agent doing it: the inspect branch lights up (Groot: green/orange).
        select_agent(app, agent)
        await until(pilot, lambda: app.bt.agent_id == agent, 5, "BT view follows the selection")
        await until(pilot, lambda: app.bt.states_by_name().get("IsTaskInspect") is NodeState.SUCCESS, 20,
                    "IsTaskInspect success")
        assert app.bt.states_by_name() != {}
        label = _label(app.bt, "IsTaskInspect")
        assert "green" in "".join(str(s.style) for s in label.spans)
        idx = next(n.index for n in app.bt._root.walk() if n.name == "IsTaskInspect")
        assert before[agent].get(str(idx), NodeState.IDLE) is not NodeState.SUCCESS
        # Screenshot of the running system at 120×40.
        await pilot.pause(0.5)
        svg = open(app.save_screenshot("live.svg", str(tmp_path))).read()
        for needle in ("Fleet", "Tasks", "Map", "Behaviour&#160;tree", "Events", "dash_inspect", "uav_5",
                       "GCS&#160;connected", "IsTaskInspect", "5/5&#160;connected"):
            assert needle in svg, needle


def _near(p, q, tol: float = 1e-3) -> bool:
    return p is not None and all(abs(a - b) < tol for a, b in zip(p, q))


def _label(bt: BTView, name: str):
    stack = [bt.root]
    while stack:
        n = stack.pop()
        if n.data is not None and n.data.name == name:
            return n.label
        stack.extend(n.children)
    raise KeyError(name)


async def test_rejected_task_shows_the_gcs_reason(system):
    app = make_app(system)
    async with app.run_test(size=(100, 30)) as pilot:
        await until(pilot, lambda: app.gcs_connected is True, what="GCS")
        form = await open_form(pilot, app)
        form.query_one("#id").value = "dash_bad"
        form.query_one("#waypoints").value = "0,0,2; 500,0,2"
        await until(pilot, lambda: "outside" in str(form.query_one("#check").render()), 5, "local check")
        await pilot.press("ctrl+s")
        await until(pilot, lambda: form.last_answer is not None, 10, "the GCS's answer")
        assert form.last_answer.result == "rejected"
        assert "outside the world's bounds" in form.last_answer.reason
        shown = str(form.query_one("#answer").render())
        assert "REJECTED" in shown and "outside the world's bounds" in shown


async def test_sim_battery_and_link(system):
    app = make_app(system)
    async with app.run_test(size=(120, 40)) as pilot:
        await until(pilot, lambda: app.fleet.row_count == 5, what="fleet")
        select_agent(app, "uav_5")
        await until(pilot, lambda: app.selected_agent == "uav_5", 5, "selection")
        await pilot.press("b")
        await until(pilot, lambda: isinstance(app.screen, SetBattery), 5, "battery dialog")
        app.screen.query_one("#level").value = "40"
        await pilot.press("enter")
        await until(pilot, lambda: abs((app.snapshot.agent("uav_5").battery or 0) - 0.4) < 0.03, 15,
                    "battery at 40 %")
        # Cut the vehicle's links in the stub (SIM_LINK_CUT, as the campaigns do), then restore them.
        from acw.simctl import get_param

        v5, key = system.fleet.by_id("uav_5"), load_key(system.key_file)
        await pilot.press("l")
        await until(pilot, lambda: "uav_5" in app.cut_links, 10, "cut acknowledged")
        assert await get_param(v5, "SIM_LINK_CUT", key=key) == 1.0
        assert "cut" in str(app.fleet.get_row("uav_5")[2])
        await pilot.press("l")
        await until(pilot, lambda: "uav_5" not in app.cut_links, 10, "restore acknowledged")
        assert await get_param(v5, "SIM_LINK_CUT", key=key) == 0.0
        await until(pilot, lambda: app.snapshot.agent("uav_5").connected, 30, "uav_5 connected")


async def test_gcs_crash_keeps_the_form_and_reconnects(system):
    app = make_app(system)
    async with app.run_test(size=(100, 30)) as pilot:
        await until(pilot, lambda: app.gcs_connected is True, what="GCS")
        form = await open_form(pilot, app)
        form.query_one("#id").value = "dash_after_crash"
        form.query_one("#waypoints").value = "2,2,3"
        system.kill("gcs")  # kill -9
        await until(pilot, lambda: app.gcs_connected is False, 15, "GCS lost")
        await until(pilot, lambda: "GCS lost" in screen_text(app), 5, "GCS lost shown")
        await pilot.press("ctrl+s")
        await until(pilot, lambda: form.last_answer is not None, 15, "send fails")
        assert not form.last_answer.ok and "kept" in form.last_answer.reason
        assert app.screen is form
        assert form.query_one("#id").value == "dash_after_crash" and form.query_one("#waypoints").value == "2,2,3"
        system.start_gcs()  # same database
        await until(pilot, lambda: app.gcs_connected is True, 30, "GCS back")
        assert form.query_one("#waypoints").value == "2,2,3"
        form.last_answer = None
        await pilot.press("ctrl+s")
        await until(pilot, lambda: form.last_answer is not None, 15, "answer after restart")
        assert form.last_answer.ok, form.last_answer
        await pilot.press("escape")
        await until(pilot, lambda: app.snapshot.task("dash_after_crash") is not None, 15, "task listed")
        assert app.snapshot.task("dash_inspect") is not None  # the restarted GCS kept the earlier task
        await until(pilot, lambda: sum(a.connected for a in app.snapshot.agents) == 5, 40, "agents rejoin")


async def test_change_and_cancel_a_task(system):
    app = make_app(system)
    async with app.run_test(size=(120, 40)) as pilot:
        await until(pilot, lambda: app.snapshot.task("dash_after_crash") is not None, what="task listed")
        app.tasks.focus()
        app.tasks.move_cursor(row=app.tasks.get_row_index("dash_after_crash"))
        await pilot.press("e")
        await until(pilot, lambda: isinstance(app.screen, TaskForm), 5, "edit form")
        form = app.screen
        assert form.query_one("#id").value == "dash_after_crash" and form.query_one("#waypoints").value == "2,2,3"
        form.query_one("#waypoints").value = "2,2,3; 3,3,3"
        await pilot.press("ctrl+s")
        await until(pilot, lambda: form.last_answer is not None, 10, "answer")
        assert form.last_answer.result == "updated", form.last_answer
        await pilot.press("escape")
        await until(pilot, lambda: len(app.snapshot.task("dash_after_crash").waypoints) == 2, 10, "update shown")
        app.tasks.focus()
        app.tasks.move_cursor(row=app.tasks.get_row_index("dash_after_crash"))
        await pilot.press("x")
        await until(pilot, lambda: isinstance(app.screen, Confirm), 5, "cancel asks")
        await pilot.press("y")
        await until(pilot, lambda: app.snapshot.task("dash_after_crash").state == "cancelled", 10, "cancelled")


async def test_move_human_and_grant_a_delivery(system):
    app = make_app(system)
    async with app.run_test(size=(120, 40)) as pilot:
        await until(pilot, lambda: sum(a.connected for a in app.snapshot.agents) == 5, 30, "agents")
        # Move human_target_3 through its dialog.
        from console.dashboard.screens.prompt import MoveHuman

        await pilot.press("h")
        await until(pilot, lambda: isinstance(app.screen, MoveHuman), 5, "move dialog")
        app.screen.query_one("#human").value = "human_target_3"
        await pilot.pause(0.1)
        app.screen.query_one("#position").value = "6 18 1.8"
        await pilot.press("enter")
        await until(pilot, lambda: _near(app.snapshot.humans.get("human_target_3"), (6.0, 18.0, 1.8)), 10, "moved")
        # A delivery: the Physical-ACW fetches the hammer, flies to the human and waits for the operator.
        form = await open_form(pilot, app)
        form.query_one("#type").value = "deliver"
        form.query_one("#id").value = "dash_deliver"
        form.query_one("#tool").value = "hammer"
        form.query_one("#human").value = "human_target_1"
        await until(pilot, lambda: "✓" in str(form.query_one("#check").render()), 5, "valid deliver")
        await pilot.press("ctrl+s")
        await until(pilot, lambda: form.last_answer is not None, 10, "answer")
        assert form.last_answer.ok, form.last_answer
        await pilot.press("escape")
        await until(pilot, lambda: any(a.waiting_permission for a in app.snapshot.agents), 60, "permission request")
        waiting = next(a.id for a in app.snapshot.agents if a.waiting_permission)
        assert waiting == "uav_1" and "✋" in str(app.fleet.get_row(waiting)[0])
        await pilot.press("g")
        await until(pilot, lambda: any("permission granted" in e.text for e in app.events.events), 15, "granted")
        await until(pilot, lambda: app.snapshot.task("dash_deliver").state == "succeeded", 40, "delivered")


async def test_mission_over_asks_for_confirmation(system):
    app = make_app(system)
    async with app.run_test(size=(100, 30)) as pilot:
        await until(pilot, lambda: app.gcs_connected is True, what="GCS")
        await pilot.press("M")
        await until(pilot, lambda: isinstance(app.screen, Confirm), 5, "confirmation")
        await pilot.press("n")
        await pilot.pause(0.5)
        assert not app.snapshot.mission_over
        await pilot.press("M")
        await until(pilot, lambda: isinstance(app.screen, Confirm), 5, "confirmation")
        await pilot.press("y")
        await until(pilot, lambda: app.snapshot.mission_over or app.gcs_connected is False, 15, "mission over")
        assert any("mission over" in e.text.lower() for e in app.events.events)
