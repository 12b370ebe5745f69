"""Small forms: move a human, set a battery level."""

from __future__ import annotations

from typing import Any

from textual import on
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Horizontal, Vertical
from textual.screen import ModalScreen
from textual.validation import Function, Number
from textual.widgets import Button, Input, Label, Select, Static

from acw.world import World


def _xyz(text: str) -> tuple[float, float, float] | None:
    parts = [p for p in text.replace(",", " ").split() if p]
    if len(parts) != 3:
        return None
    try:
        x, y, z = (float(p) for p in parts)
    except ValueError:
        return None
    return x, y, z


class MoveHuman(ModalScreen[tuple[str, tuple[float, float, float]] | None]):
    """Pick a human and a new position inside the world's bounds."""

    BINDINGS = [Binding("escape", "dismiss(None)", "Close")]

    def __init__(self, world: World, humans: dict[str, Any]) -> None:
        super().__init__()
        self.world = world
        self.humans = humans or dict(world.humans)

    def compose(self) -> ComposeResult:
        ids = sorted(self.humans) or ["?"]
        with Vertical(id="dialog"):
            yield Label("Move a human target", id="question")
            yield Select([(h, h) for h in ids], value=ids[0], allow_blank=False, id="human", compact=True)
            yield Input(self._pos(ids[0]), placeholder="x y z", id="position", compact=True,
                        validators=[Function(self._valid, "x y z inside the world's bounds")])
            yield Static(id="check")
            with Horizontal(id="dialog-buttons"):
                yield Button("Move", variant="primary", id="ok")
                yield Button("Close", id="no")

    def on_mount(self) -> None:
        self.query_one("#position", Input).focus()

    def _pos(self, hid: str) -> str:
        p = self.humans.get(hid)
        return " ".join(f"{round(c, 3):g}" for c in p) if p else ""

    def _valid(self, text: str) -> bool:
        p = _xyz(text)
        return p is not None and self.world.in_bounds(p)

    @on(Select.Changed, "#human")
    def _human(self, event: Select.Changed) -> None:
        self.query_one("#position", Input).value = self._pos(str(event.value))

    @on(Input.Changed, "#position")
    def _changed(self, event: Input.Changed) -> None:
        ok = event.validation_result is None or event.validation_result.is_valid
        self.query_one("#check", Static).update("" if ok else "✗ x y z inside the world's bounds")

    @on(Input.Submitted)
    @on(Button.Pressed, "#ok")
    def _ok(self) -> None:
        text = self.query_one("#position", Input).value
        pos = _xyz(text)
        if pos is not None and self._valid(text):
            self.dismiss((str(self.query_one("#human", Select).value), pos))

    @on(Button.Pressed, "#no")
    def _no(self) -> None:
        self.dismiss(None)


class SetBattery(ModalScreen[float | None]):
    """A battery level in percent for a simulated vehicle."""

    BINDINGS = [Binding("escape", "dismiss(None)", "Close")]

    def __init__(self, vehicle: str, current: float | None) -> None:
        super().__init__()
        self.vehicle = vehicle
        self.current = current

    def compose(self) -> ComposeResult:
        with Vertical(id="dialog"):
            yield Label(f"Set the battery of {self.vehicle} (simulation), %", id="question")
            value = "" if self.current is None else f"{self.current * 100:.0f}"
            yield Input(value, placeholder="0-100", id="level", compact=True,
                        validators=[Number(minimum=0, maximum=100)])
            with Horizontal(id="dialog-buttons"):
                yield Button("Set", variant="primary", id="ok")
                yield Button("Close", id="no")

    @on(Input.Submitted)
    @on(Button.Pressed, "#ok")
    def _ok(self) -> None:
        inp = self.query_one("#level", Input)
        if inp.validate(inp.value) is None or inp.validate(inp.value).is_valid:  # type: ignore[union-attr]
            self.dismiss(float(inp.value) / 100.0)

    @on(Button.Pressed, "#no")
    def _no(self) -> None:
        self.dismiss(None)
