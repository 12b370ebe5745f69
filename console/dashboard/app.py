"""The operator dashboard app: panes, polling the GCS, and the operator's actions."""

from __future__ import annotations

import asyncio
from collections.abc import Awaitable, Callable
from pathlib import Path
from typing import Any

from textual import on, work
from textual.app import App, ComposeResult
from textual.binding import Binding
from textual.containers import Container, Vertical
from textual.reactive import reactive
from textual.widgets import DataTable, Footer

from acw import paths
from acw.world import World
from console.dashboard.actions import ACTIONS
from console.dashboard.commands import DashboardCommands
from console.dashboard.model import Answer, DashboardState, Severity
from console.dashboard.screens.confirm import Confirm
from console.dashboard.screens.help import HelpScreen
from console.dashboard.screens.prompt import MoveHuman, SetBattery
from console.dashboard.screens.task_form import TaskForm
from console.dashboard.source import DashboardSource, SimControls, SourceError
from console.dashboard.widgets import BTView, EventLog, FleetTable, GcsStatus, TasksTable, Timeline, WorldMap

PANES = ("tasks", "map", "bt", "events")
SEVERITIES = [Severity.DEBUG, Severity.INFO, Severity.WARNING, Severity.ERROR]
TREES_DIR = paths.ROOT / "onboard" / "trees"


class DashboardApp(App[None]):
    """Fleet, tasks, map, behaviour tree and events of a running GCS."""

    CSS_PATH = "dashboard.tcss"
    TITLE = "acw dashboard"
    COMMANDS = App.COMMANDS | {DashboardCommands}
    # Help first, so even an 80-column footer shows where the other keys are.
    BINDINGS = [Binding(s.key, s.action, s.footer, show=s.show)
                for s in sorted(ACTIONS, key=lambda s: s.action != "help")]

    view: reactive[str] = reactive("tasks")
    selected_agent: reactive[str] = reactive("")

    def __init__(self, source: DashboardSource, world: World, *, sim: SimControls | None = None,
                 poll_interval: float = 0.5, timeout: float = 2.0, trees_dir: Path = TREES_DIR,
                 max_monitor_number: int = 8, on_exit: Callable[[], Awaitable[None]] | None = None) -> None:
        super().__init__()
        self.source = source
        self.world = world
        self.sim = sim
        self.poll_interval = poll_interval
        self.timeout = timeout
        self.trees_dir = trees_dir
        self.max_monitor_number = max_monitor_number
        self.on_exit_hook = on_exit
        self.snapshot = DashboardState()
        self.gcs_connected: bool | None = None
        self.form_draft: dict[str, str] = {}  # survives GCS loss, failed sends and closing the form
        self.cut_links: set[str] = set()
        self.polls = 0
        self._last_error = ""

    def check_action(self, action: str, parameters: tuple[object, ...]) -> bool | None:
        """No simulation controls on real vehicles: their keys leave the footer."""
        if action in ("set_battery", "toggle_link") and self.sim is None:
            return False
        return True

    # ------------------------------------------------------------------ layout

    def compose(self) -> ComposeResult:
        yield GcsStatus(id="gcs-status")
        with Container(id="panes"):
            yield FleetTable(id="fleet")
            with Vertical(id="tasks", classes="pane"):
                yield TasksTable(id="tasks-table")
                yield Timeline(id="timeline")
            yield WorldMap(self.world, id="map", classes="pane")
            yield EventLog(id="events", classes="pane")
            yield BTView(self.trees_dir, id="bt", classes="pane")
        yield Footer()

    def on_mount(self) -> None:
        # References, not queries: a modal screen on top must not hide the panes from updates.
        self.fleet = self.query_one(FleetTable)
        self.tasks = self.query_one(TasksTable)
        self.timeline = self.query_one(Timeline)
        self.map = self.query_one(WorldMap)
        self.bt = self.query_one(BTView)
        self.events = self.query_one(EventLog)
        self.gcs_status = self.query_one(GcsStatus)
        self.main_screen = self.screen
        self.main_screen.query_one("#tasks").border_title = "Tasks"
        self._layout(self.size.width, self.size.height)
        self.watch_view(self.view)
        self.events.set_filters()
        self.fleet.focus()
        self._poll()

    def on_resize(self, event) -> None:
        self._layout(event.size.width, event.size.height)

    def _layout(self, width: int, height: int) -> None:
        if hasattr(self, "main_screen"):
            self.main_screen.set_class(width < 110 or height < 32, "-compact")

    def watch_view(self, view: str) -> None:
        if not hasattr(self, "main_screen"):
            return
        for pane in PANES:
            self.main_screen.query_one(f"#{pane}").set_class(pane == view, "-shown")

    def watch_selected_agent(self, agent: str) -> None:
        if hasattr(self, "map"):
            self.map.selected = agent
            self.bt.show(self.snapshot.agent(agent))

    # ------------------------------------------------------------------ the GCS

    @work(exclusive=True, group="poll")
    async def _poll(self) -> None:
        await self.source.start()
        while True:
            try:
                snap = await asyncio.wait_for(self.source.status(), self.timeout * 3)
            except (TimeoutError, SourceError, OSError, ConnectionError) as e:
                self._set_connected(False, str(e) or type(e).__name__)
            except Exception as e:  # a status document we cannot read: say so, keep going
                self._bad_status(e)
            else:
                self._set_connected(True)
                try:
                    self.apply(snap)
                except Exception as e:
                    self._bad_status(e)
            self.polls += 1
            await asyncio.sleep(self.poll_interval)

    def _bad_status(self, error: Exception) -> None:
        text = f"cannot show the GCS's status: {type(error).__name__}: {error}"
        if text != self._last_error:
            self._last_error = text
            self.events.note(text, Severity.ERROR)

    def _set_connected(self, up: bool, why: str = "") -> None:
        if up == self.gcs_connected:
            return
        log = self.events
        if up and self.gcs_connected is False:
            log.note("GCS is back", Severity.WARNING)
        elif not up:
            log.note(f"GCS lost ({why}), reconnecting…" if self.gcs_connected else f"GCS not answering ({why})",
                     Severity.ERROR)
        self.gcs_connected = up
        self.gcs_status.connected = up
        self.main_screen.set_class(not up, "-gcs-lost")

    def apply(self, snap: DashboardState) -> None:
        """Show a snapshot in every pane."""
        self.snapshot = snap
        fleet = self.fleet
        fleet.show(snap, self.cut_links)
        if not self.selected_agent and snap.agents:
            self.selected_agent = fleet.selected_agent or snap.agents[0].id
        self.tasks.show(snap)
        self.timeline.show(snap)
        self.map.show(snap)
        self.bt.show(snap.agent(self.selected_agent))
        self.events.add(snap.events)
        bits = []
        if snap.plan_version is not None:
            bits.append(f"plan v{snap.plan_version}")
        if snap.time is not None:
            bits.append(f"t={snap.time:.0f}s")
        waiting = [a.id for a in snap.agents if a.waiting_permission]
        if waiting:
            bits.append("waiting for permission: " + ", ".join(waiting) + " (g)")
        if snap.dropped_frames:
            bits.append(f"refused {snap.dropped_frames} unsigned/forged/replayed frames")
        if snap.mission_over:
            bits.append("MISSION OVER")
        self.gcs_status.detail = "  ·  ".join(bits)

    @on(DataTable.RowHighlighted, "#fleet")
    def _agent_highlighted(self, event: DataTable.RowHighlighted) -> None:
        if event.row_key.value:
            self.selected_agent = str(event.row_key.value)

    async def _call(self, what: str, coro: Awaitable[Any]) -> Answer:
        """Run an operator action against the GCS, report the answer, never raise."""
        try:
            answer = Answer.parse(await asyncio.wait_for(coro, self.timeout * 3))
        except (TimeoutError, SourceError, OSError) as e:
            answer = Answer("timeout", f"GCS not answering ({e or type(e).__name__})")
        except Exception as e:
            answer = Answer("failed", f"{type(e).__name__}: {e}")
        text = f"{what}: {answer.result}" + (f" — {answer.reason}" if answer.reason not in ("", answer.result) else "")
        self.notify(text, severity="information" if answer.ok else "error", timeout=6)
        self.events.note(text, Severity.INFO if answer.ok else Severity.ERROR)
        return answer

    # ------------------------------------------------------------------ actions

    async def send_task(self, data: dict[str, Any]) -> Answer:
        """The task form's send: the GCS's answer, logged."""
        try:
            answer = Answer.parse(await asyncio.wait_for(self.source.add_task(data), self.timeout * 3))
        except TimeoutError:
            raise SourceError("timed out") from None
        except OSError as e:
            raise SourceError(str(e)) from None
        text = f"task {data.get('id')}: {answer.result}" + (f" — {answer.reason}" if answer.reason not in ("", answer.result) else "")
        self.events.note(text, Severity.INFO if answer.ok else Severity.ERROR)
        return answer

    def _open_form(self, draft: dict[str, str], editing: bool) -> None:
        self.push_screen(TaskForm(self.world, draft, self.send_task, editing=editing,
                                  max_monitor_number=self.max_monitor_number))

    def action_add_task(self) -> None:
        d = self.form_draft
        if not d.get("id") or d.get("id") == d.get("sent_id"):
            d["id"] = self.next_task_id()
        self._open_form(self.form_draft, editing=False)

    def next_task_id(self) -> str:
        used = {t.id for t in self.snapshot.tasks}
        n = len(used) + 1
        while f"task_{n}" in used:
            n += 1
        return f"task_{n}"

    def action_edit_task(self) -> None:
        tid = self.tasks.selected_task
        task = self.snapshot.task(tid) if tid else None
        if task is None:
            self.notify("select a task in the tasks table first", severity="warning")
            return
        draft = TaskForm.draft_from_task(task.as_form_data())
        self._open_form(draft, editing=True)

    def action_cancel_task(self) -> None:
        tid = self.tasks.selected_task
        if not tid:
            self.notify("select a task in the tasks table first", severity="warning")
            return

        def answered(yes: bool | None) -> None:
            if yes:
                self.run_worker(self._call(f"cancel {tid}", self.source.cancel_task(tid)))

        self.push_screen(Confirm(f"Cancel task {tid}?", yes="Cancel task"), answered)

    def action_permit(self) -> None:
        waiting = [a.id for a in self.snapshot.agents if a.waiting_permission]
        agent = self.selected_agent if self.selected_agent in waiting else (waiting[0] if waiting else self.selected_agent)
        if not agent:
            self.notify("no agent selected", severity="warning")
            return
        self.run_worker(self._call(f"permission for {agent}", self.source.permit(agent)))

    def action_move_human(self) -> None:
        def moved(result: tuple[str, tuple[float, float, float]] | None) -> None:
            if result:
                hid, pos = result
                self.run_worker(self._call(f"move {hid}", self.source.move_human(hid, pos)))

        self.push_screen(MoveHuman(self.world, dict(self.snapshot.humans)), moved)

    def action_mission_over(self) -> None:
        def answered(yes: bool | None) -> None:
            if yes:
                self.run_worker(self._call("mission over", self.source.mission_over()))

        self.push_screen(Confirm("Declare the mission over? Every agent will park and land.", yes="Mission over"),
                         answered)

    def _sim_target(self) -> str | None:
        if self.sim is None:
            self.notify("simulation controls are not available (no SITL stub)", severity="warning")
            return None
        if not self.selected_agent:
            self.notify("no agent selected", severity="warning")
            return None
        return self.selected_agent

    def action_set_battery(self) -> None:
        vid = self._sim_target()
        if vid is None:
            return
        agent = self.snapshot.agent(vid)

        def chosen(level: float | None) -> None:
            if level is not None and self.sim is not None:
                self.run_worker(self._call(f"battery of {vid} → {level:.0%}", self.sim.set_battery(vid, level)))

        self.push_screen(SetBattery(vid, agent.battery if agent else None), chosen)

    def action_toggle_link(self) -> None:
        vid = self._sim_target()
        if vid is None or self.sim is None:
            return
        up = vid in self.cut_links
        self.run_worker(self._set_link(vid, up))

    async def _set_link(self, vid: str, up: bool) -> None:
        assert self.sim is not None
        answer = await self._call(f"link of {vid} {'restored' if up else 'cut'}", self.sim.set_link(vid, up))
        if answer.ok:
            (self.cut_links.discard if up else self.cut_links.add)(vid)
            self.fleet.show(self.snapshot, self.cut_links)

    def action_cycle_severity(self) -> None:
        log = self.events
        nxt = SEVERITIES[(SEVERITIES.index(log.min_severity) + 1) % len(SEVERITIES)]
        log.set_filters(min_severity=nxt)
        self.notify(f"events: {nxt.value} and above")

    def action_filter_agent(self) -> None:
        log = self.events
        agent = "" if log.agent_filter else self.selected_agent
        log.set_filters(agent=agent)
        self.notify(f"events: {'agent ' + agent if agent else 'all agents'}")

    def action_view(self, pane: str) -> None:
        if pane in PANES:
            self.view = pane
            target = self.tasks if pane == "tasks" else self.main_screen.query_one(f"#{pane}")
            target.focus()

    def action_help(self) -> None:
        self.push_screen(HelpScreen())

    async def action_quit(self) -> None:
        self.exit()

    async def on_unmount(self) -> None:
        try:
            await self.source.close()
        except Exception:
            pass
        if self.on_exit_hook:
            await self.on_exit_hook()
