"""Add or change a task: validated as you type, answered by the GCS."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from rich.text import Text
from textual import on, work
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical, VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Button, Input, Label, Select, Static

from acw.world import World
from console.dashboard.form_data import FORM_TYPES, check, format_waypoints
from console.dashboard.model import Answer
from console.dashboard.source import SourceError

FIELD_IDS = ("id", "waypoints", "human", "distance", "number", "tool")


def _field_of(reason: str) -> str:
    """Which field a validation reason is about (to mark it red)."""
    r = reason.lower()
    for key, fid in (("waypoint", "waypoints"), ("distance", "distance"), ("number", "number"),
                     ("tool", "tool"), ("human", "human"), ("task id", "id")):
        if key in r:
            return fid
    return ""


class TaskForm(ModalScreen[None]):
    """The task intake form. Its fields live in `draft`, owned by the app, so nothing typed
    is lost when the GCS goes away, the send fails or the form is closed and reopened."""

    BINDINGS = [
        Binding("escape", "close", "Close"),
        Binding("ctrl+s", "send", "Send", priority=True),
    ]

    def __init__(self, world: World, draft: dict[str, str], send: Callable[[dict[str, Any]], Any],
                 *, editing: bool = False, max_monitor_number: int = 8) -> None:
        super().__init__()
        self.world = world
        self.draft = draft
        self.send_intake = send
        self.editing = editing
        self.max_monitor_number = max_monitor_number
        self.last_answer: Answer | None = None
        self.draft.setdefault("type", "inspect")

    def compose(self) -> ComposeResult:
        humans = [(h, h) for h in sorted(self.world.humans)]
        tools = [(f"{t} ({self.world.tools[t].mass:g} kg)", t) for t in sorted(self.world.tools)]
        d = self.draft
        with Vertical(id="form"):
            yield Label("Change task" if self.editing else "New task", id="form-title")
            with VerticalScroll(id="form-fields"):
                with Horizontal(classes="row"):
                    yield Label("Type", classes="field-label")
                    yield Select([(t, t) for t in FORM_TYPES], value=d.get("type", "inspect"), allow_blank=False,
                                 id="type", compact=True)
                with Horizontal(classes="row"):
                    yield Label("Id", classes="field-label")
                    yield Input(d.get("id", ""), placeholder="a new id adds, an existing one changes", id="id", compact=True)
                with Horizontal(classes="row inspect"):
                    yield Label("Waypoints", classes="field-label")
                    yield Input(d.get("waypoints", ""), placeholder="x,y,z; x,y,z; …", id="waypoints", compact=True)
                with Horizontal(classes="row monitor deliver"):
                    yield Label("Human", classes="field-label")
                    yield Select(humans, value=d.get("human") or humans[0][1], allow_blank=False, id="human",
                                 compact=True)
                with Horizontal(classes="row monitor"):
                    yield Label("Distance m", classes="field-label")
                    yield Input(d.get("distance", ""), placeholder="metres, e.g. 1.5", id="distance", compact=True)
                with Horizontal(classes="row monitor"):
                    yield Label("Number", classes="field-label")
                    yield Input(d.get("number", ""), placeholder="agents, e.g. 2", id="number", compact=True)
                with Horizontal(classes="row deliver"):
                    yield Label("Tool", classes="field-label")
                    yield Select(tools, value=d.get("tool") or tools[0][1], allow_blank=False, id="tool", compact=True)
            yield Static(id="check")
            yield Static(id="answer")
            with Horizontal(id="form-buttons"):
                yield Button("Send", variant="primary", id="send")
                yield Button("Close", id="close")

    def on_mount(self) -> None:
        self._show_type(self.draft["type"])
        self._validate()
        self.query_one("#id", Input).focus()

    def fields(self) -> dict[str, str]:
        out = {"type": str(self.query_one("#type", Select).value)}
        for fid in FIELD_IDS:
            w = self.query_one(f"#{fid}")
            if isinstance(w, Input):
                out[fid] = w.value
            else:
                assert isinstance(w, Select)  # every other field of the form is a Select
                out[fid] = str(w.value)
        return out

    def _show_type(self, ttype: str) -> None:
        for row in self.query(".row"):
            if "inspect" in row.classes or "monitor" in row.classes or "deliver" in row.classes:
                row.display = ttype in row.classes

    def _validate(self) -> None:
        self.draft.update(self.fields())
        _data, task, reason = check(self.draft, self.world, self.max_monitor_number)
        box = self.query_one("#check", Static)
        if task:
            box.update(Text("✓ " + task.describe(), style="green"))
        else:
            box.update(Text("✗ " + reason, style="bold red"))
        box.set_class(task is None, "-invalid")
        bad = "" if task else _field_of(reason)
        for fid in FIELD_IDS:
            self.query_one(f"#{fid}").set_class(fid == bad, "-invalid")

    @on(Input.Changed)
    def _input_changed(self) -> None:
        self._validate()

    @on(Select.Changed)
    def _select_changed(self, event: Select.Changed) -> None:
        if event.select.id == "type":
            self._show_type(str(event.value))
        self._validate()

    @on(Input.Submitted)
    def _submitted(self) -> None:
        self.action_send()

    @on(Button.Pressed, "#send")
    def _send_pressed(self) -> None:
        self.action_send()

    @on(Button.Pressed, "#close")
    def _close_pressed(self) -> None:
        self.action_close()

    def action_close(self) -> None:
        self.dismiss(None)

    def action_send(self) -> None:
        self._validate()
        data, _task, reason = check(self.draft, self.world, self.max_monitor_number)
        if data is None:
            self.show_answer(Answer("rejected", f"not sent: {reason}"))
            return
        self._send(data)

    @work(exclusive=True, group="task-form-send")
    async def _send(self, data: dict[str, Any]) -> None:
        self.query_one("#answer", Static).update(Text(f"sending {data['id']}…", style="italic"))
        try:
            answer = Answer.parse(await self.send_intake(data))
        except SourceError as e:
            answer = Answer("timeout", f"GCS not answering ({e}); your input is kept, send again when it is back")
        except Exception as e:  # never lose the form over an unexpected error
            answer = Answer("failed", f"{type(e).__name__}: {e}; your input is kept")
        self.show_answer(answer)
        if answer.ok and not self.editing:
            # Sent and held by the GCS: the next new task starts from a fresh id.
            self.draft["sent_id"] = self.draft.get("id", "")

    def show_answer(self, answer: Answer) -> None:
        self.last_answer = answer
        style = "bold green" if answer.ok else "bold white on red"
        if answer.result == "replaced":
            style = "bold black on yellow"
        text = Text(f"GCS: {answer.result.upper()}", style=style)
        if answer.reason:
            text.append(f"  {answer.reason}")
        self.query_one("#answer", Static).update(text)

    @staticmethod
    def draft_from_task(task: Mapping[str, Any]) -> dict[str, str]:
        d = {"type": str(task.get("type", "inspect")), "id": str(task.get("id", ""))}
        if "waypoints" in task:
            d["waypoints"] = format_waypoints(task["waypoints"])
        for k in ("human", "tool"):
            if k in task:
                d[k] = str(task[k])
        for k in ("distance", "number"):
            if k in task:
                d[k] = f"{task[k]:g}" if isinstance(task[k], float) else str(task[k])
        return d
