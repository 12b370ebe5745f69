"""Every operator action once: its key, its action name and what it does.

The app's bindings, the help screen and the command palette are all built from this list,
so a new action shows up in all three.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class ActionSpec:
    key: str  # Textual key spec ("a", "M", "question_mark,f1")
    action: str  # the app's action (without "action_")
    title: str  # command palette / help text
    help: str
    show: bool = True  # in the footer
    group: str = "Operator"
    short: str = ""  # footer label (default: title)

    @property
    def footer(self) -> str:
        return self.short or self.title


ACTIONS: list[ActionSpec] = [
    ActionSpec("a", "add_task", "Add task", "Open the task form: inspect, monitor or deliver a tool", short="Add"),
    ActionSpec("e", "edit_task", "Change task", "Open the form prefilled with the selected task (same id updates it)",
               short="Change"),
    ActionSpec("x,delete", "cancel_task", "Cancel task", "Cancel the selected task (asks first)", short="Cancel"),
    ActionSpec("g", "permit", "Grant delivery", "Give permission to the agent waiting to hand over a tool",
               short="Permit"),
    ActionSpec("h", "move_human", "Move human", "Move a human target to a new position", short="Human"),
    ActionSpec("M", "mission_over", "Mission over", "Declare the mission over: every agent parks and lands (asks first)"),
    ActionSpec("b", "set_battery", "Set battery (sim)", "Set the selected vehicle's battery level", group="Simulation",
               short="Battery"),
    ActionSpec("l", "toggle_link", "Cut/restore link (sim)", "Cut or restore the selected vehicle's links", group="Simulation",
               short="Link"),
    ActionSpec("s", "cycle_severity", "Filter severity", "Events: cycle the minimum severity shown", show=False, group="View"),
    ActionSpec("f", "filter_agent", "Filter by agent", "Events: show only the selected agent's (again: all)", show=False, group="View"),
    ActionSpec("1", "view('tasks')", "Show tasks", "Small terminals: show the tasks pane", show=False, group="View"),
    ActionSpec("2", "view('map')", "Show map", "Small terminals: show the map pane", show=False, group="View"),
    ActionSpec("3", "view('bt')", "Show behaviour tree", "Small terminals: show the selected agent's tree", show=False, group="View"),
    ActionSpec("4", "view('events')", "Show events", "Small terminals: show the event log", show=False, group="View"),
    ActionSpec("question_mark,f1", "help", "Help", "Every key binding"),
    ActionSpec("q", "quit", "Quit", "Leave the dashboard (the GCS keeps running)"),
]

# Keys Textual gives every app, listed on the help screen.
BUILTIN_KEYS = [
    ("ctrl+p", "Command palette: every action by name"),
    ("tab / shift+tab", "Move focus between panes"),
    ("↑ ↓ ← → / mouse", "Move the cursor in tables and the tree; click to select"),
    ("enter / ctrl+s", "In a form: send"),
    ("escape", "Close a form or dialog"),
]


def key_label(key: str) -> str:
    return " / ".join({"question_mark": "?", "delete": "del"}.get(k, k) for k in key.split(","))
