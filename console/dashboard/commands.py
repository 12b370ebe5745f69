"""Command palette entries for every operator action."""

from __future__ import annotations

from functools import partial

from textual.command import DiscoveryHit, Hit, Hits, Provider

from console.dashboard.actions import ACTIONS, key_label


class DashboardCommands(Provider):
    """Every action of `ACTIONS`, found by its title."""

    def _run(self, action: str) -> None:
        self.app.call_later(self.app.run_action, action)

    async def discover(self) -> Hits:
        for spec in ACTIONS:
            yield DiscoveryHit(spec.title, partial(self._run, spec.action), help=f"{spec.help} [{key_label(spec.key)}]")

    async def search(self, query: str) -> Hits:
        matcher = self.matcher(query)
        for spec in ACTIONS:
            score = matcher.match(spec.title)
            if score > 0:
                yield Hit(score, matcher.highlight(spec.title), partial(self._run, spec.action),
                          text=spec.title, help=f"{spec.help} [{key_label(spec.key)}]")
