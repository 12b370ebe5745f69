"""Every key binding of the dashboard."""

from __future__ import annotations

from rich.table import Table
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Static

from console.dashboard.actions import ACTIONS, BUILTIN_KEYS, key_label


def help_table() -> Table:
    table = Table(title="acw dashboard — keys", expand=True, show_edge=False)
    table.add_column("Key", style="bold cyan", no_wrap=True)
    table.add_column("Action", style="bold")
    table.add_column("What it does")
    group = ""
    for spec in ACTIONS:
        if spec.group != group:
            group = spec.group
            table.add_section()
        table.add_row(key_label(spec.key), spec.title, spec.help)
    table.add_section()
    for key, what in BUILTIN_KEYS:
        table.add_row(key, "", what)
    return table


class HelpScreen(ModalScreen[None]):
    BINDINGS = [Binding("escape,q,question_mark,f1", "dismiss(None)", "Close")]

    def compose(self) -> ComposeResult:
        with VerticalScroll(id="help"):
            yield Static(help_table())
            yield Static("Lost agents and low batteries are shown in red. BT colours (Groot): "
                         "[green]success[/] [red]failure[/] [dark_orange]running[/] [white]idle[/].  "
                         "Press escape to close.")
