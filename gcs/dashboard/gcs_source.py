"""The dashboard source bound to the real GCS through `gcs.client.GcsClient` (signed MAVLink).

One client is kept open; when a call fails the client is closed and a new one is made on
the next call, so a GCS that crashed and came back (maybe on new sockets) is found again.
"""

from __future__ import annotations

import argparse
import asyncio
from dataclasses import replace
from pathlib import Path
from typing import Any, Awaitable, Callable

from acw.geometry import Vec3
from gcs.dashboard.derive import EventDeriver
from gcs.dashboard.model import Answer, Snapshot
from gcs.dashboard.source import SourceError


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
            from gcs.client import GcsClient

            cm = GcsClient.from_args(self.args)
            self._client = await cm.__aenter__()
            self._cm = cm
        return self._client

    async def _call(self, fn: Callable[[Any], Awaitable[Any]]) -> Any:
        from gcs.client import GcsError, NoAnswer

        async with self._lock:
            try:
                client = await self._connected()
                return await fn(client)
            except (NoAnswer, GcsError, OSError, asyncio.TimeoutError, ConnectionError) as e:
                self.last_error = str(e) or type(e).__name__
                await self._drop()
                raise SourceError(self.last_error) from None

    async def status(self) -> Snapshot:
        raw = await self._call(lambda c: c.status())
        snap = Snapshot.from_status(raw)
        derived = self.derive(snap)
        if derived:
            snap = replace(snap, events=snap.events + tuple(derived))
        return snap

    async def add_task(self, task: dict[str, Any]) -> Answer:
        return Answer.parse(await self._call(lambda c: c.add_task(task)))

    async def cancel_task(self, task_id: str) -> Answer:
        return Answer.parse(await self._call(lambda c: c.cancel_task(task_id)))

    async def move_human(self, human: str, position: Vec3) -> Answer:
        return Answer.parse(await self._call(lambda c: c.move_human(human, tuple(position))))

    async def permit(self, agent: str) -> Answer:
        async def go(c: Any) -> Any:
            try:
                return await c.permit(agent, "")
            except TypeError:
                return await c.permit(agent)
        return Answer.parse(await self._call(go))

    async def mission_over(self) -> Answer:
        async def go(c: Any) -> Any:
            try:
                return await c.mission_over("operator (dashboard)")
            except TypeError:
                return await c.mission_over()
        return Answer.parse(await self._call(go))
