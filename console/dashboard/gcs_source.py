"""The dashboard source bound to the real GCS through `console.client.GcsClient` (signed MAVLink).

One client is kept open; when a call fails the client is closed and a new one is made on
the next call, so a GCS that crashed and came back (maybe on new sockets) is found again.
"""

from __future__ import annotations

import argparse
import asyncio
from collections.abc import Awaitable, Callable
from dataclasses import replace
from pathlib import Path
from typing import Any, cast

from acw.geometry import Vec3
from console.dashboard.derive import EventDeriver
from console.dashboard.journal_lines import journal_event
from console.dashboard.model import Answer, DashboardState, EventView
from console.dashboard.source import SourceError


class GcsSource:
    """DashboardSource over GcsClient."""

    def __init__(self, host: str, port: int, *, key: Path | None = None, insecure: bool = False,
                 timeout: float = 2.0) -> None:
        self.args = argparse.Namespace(gcs=(host, port), timeout=timeout, key=key, insecure=insecure)
        self.timeout = timeout
        self._client: Any = None
        self._cm: Any = None
        self._lock = asyncio.Lock()
        self.derive = EventDeriver()
        self.last_error = ""
        self.since = 0
        self.pages = 10
        self._reconnected = False
        self._plan_version: int | None = -1
        self._queues: dict[str, list] = {}

    async def start(self) -> None:
        pass  # connect lazily: the GCS may not be up yet

    async def close(self) -> None:
        await self._drop()

    async def _drop(self) -> None:
        cm, self._cm, self._client = self._cm, None, None
        if cm is not None:
            try:
                await cm.__aexit__(None, None, None)
            except Exception:
                pass

    async def _connected(self) -> Any:
        if self._client is None:
            from console.client import GcsClient

            cm = GcsClient.from_args(self.args)
            self._client = await cm.__aenter__()
            self._cm = cm
        return self._client

    async def _call(self, fn: Callable[[Any], Awaitable[Any]], *, request: bool = False) -> Any:
        """Run fn(client). A lost GCS raises SourceError; with `request`, a request the client
        refuses to send (GcsError, e.g. an id too long for its field) is answered as rejected."""
        from console.client import GcsError, NoAnswer

        async with self._lock:
            try:
                client = await self._connected()
                return await fn(client)
            except GcsError as e:
                if request and self._client is not None:
                    return Answer("rejected", f"not sent: {e}")
                self.last_error = str(e)
                await self._drop()
                raise SourceError(self.last_error) from None
            except (TimeoutError, NoAnswer, OSError, ConnectionError) as e:
                self.last_error = str(e) or type(e).__name__
                self._reconnected = True
                self._plan_version = -1
                await self._drop()
                raise SourceError(self.last_error) from None

    async def status(self) -> DashboardState:
        raw = await self._call(lambda c: c.status())
        snap = DashboardState.from_status(raw)
        snap = await self._with_routes(snap)
        events = await self._events()
        if events is None:  # a GCS without the events query: describe the changes ourselves
            events = self.derive(snap)
        return replace(snap, events=snap.events + tuple(events)) if events else snap

    async def _with_routes(self, snap: DashboardState) -> DashboardState:
        """Each inspector's own waypoints still to image, in flying order, from the saved plan
        (fetched again only when the plan version changes)."""
        if snap.plan_version != self._plan_version:
            try:
                doc = await self._call(lambda c: c.query("plan"))
            except SourceError:
                return snap
            self._plan_version = snap.plan_version
            self._queues = doc.get("queues", {}) if isinstance(doc, dict) else {}
        agents = []
        for a in snap.agents:
            entry = next((e for e in self._queues.get(a.id, []) if isinstance(e, dict) and e.get("id") == a.current), None)
            wps = entry.get("assigned_waypoints") if entry else None
            if wps and not a.route:
                # The GCS's plan document: each waypoint is [x, y, z].
                route = cast(tuple[Vec3, ...], tuple(tuple(float(c) for c in w) for w in wps))
                task = snap.task(a.current)
                imaged = set(task.done) if task else set()  # images since the plan: not flown again
                a = replace(a, route=tuple(w for w in route if w not in imaged))
            agents.append(a)
        return replace(snap, agents=tuple(agents))

    async def _events(self) -> list[EventView] | None:
        """New journal records, a few pages per refresh. After a reconnection the journal is
        read again from the start (a GCS on a new database numbers from 1 again)."""
        if self._reconnected:
            self.since, self._reconnected = 0, False
        out: list[EventView] = []
        for _ in range(self.pages):
            try:
                doc = await self._call(lambda c: c.query("events", str(self.since)))
            except SourceError:
                return out
            recs = doc.get("events") if isinstance(doc, dict) else None
            if recs is None:
                return None
            for r in recs:
                self.since = max(self.since, int(r.get("seq", 0) or 0))
                out.append(journal_event(r))
            if len(recs) < 50:
                break
        return out

    async def add_task(self, task: dict[str, Any]) -> Answer:
        return Answer.parse(await self._call(lambda c: c.add_task(task), request=True))

    async def cancel_task(self, task_id: str) -> Answer:
        return Answer.parse(await self._call(lambda c: c.cancel_task(task_id), request=True))

    async def move_human(self, human: str, position: Vec3) -> Answer:
        return Answer.parse(await self._call(lambda c: c.move_human(human, tuple(position)), request=True))

    async def permit(self, agent: str) -> Answer:
        async def go(c: Any) -> Any:
            try:
                return await c.permit(agent, "")
            except TypeError:
                return await c.permit(agent)
        return Answer.parse(await self._call(go, request=True))

    async def mission_over(self) -> Answer:
        async def go(c: Any) -> Any:
            try:
                return await c.mission_over("operator (dashboard)")
            except TypeError:
                return await c.mission_over()
        return Answer.parse(await self._call(go, request=True))
