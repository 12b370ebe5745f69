"""A GCS the dashboard started itself (`--start-gcs`): restarted on the same database if it
crashes, stopped when the dashboard exits. A GCS that exits 0 (mission over) stays down."""

from __future__ import annotations

import asyncio
import sys
import tempfile
from pathlib import Path


class GcsChild:
    def __init__(self, world_file: Path, fleet_file: Path, port: int, *, db: Path | None = None,
                 key_path: Path | None = None, insecure: bool = False, port_offset: int | None = None,
                 restart_delay: float = 1.0) -> None:
        self.db = db or Path(tempfile.gettempdir()) / f"acw-dashboard-gcs-{port}.db"
        self.log_path = self.db.with_suffix(".log")
        self.argv = [sys.executable, "-m", "acw_cli", "gcs", "--world", str(world_file), "--fleet", str(fleet_file),
                     "--port", str(port), "--db", str(self.db), "--quiet"]
        if port_offset is not None:
            self.argv += ["--port-offset", str(port_offset)]
        if insecure:
            self.argv.append("--insecure")
        elif key_path:
            self.argv += ["--key", str(key_path)]
        self.restart_delay = restart_delay
        self.proc: asyncio.subprocess.Process | None = None
        self.starts = 0
        self._watch: asyncio.Task | None = None
        self._stopping = False

    async def start(self) -> None:
        await self._spawn()
        self._watch = asyncio.ensure_future(self._supervise())

    async def _spawn(self) -> None:
        with open(self.log_path, "ab") as log:
            self.proc = await asyncio.create_subprocess_exec(*self.argv, stdout=log, stderr=log,
                                                             stdin=asyncio.subprocess.DEVNULL, start_new_session=True)
        self.starts += 1

    async def _supervise(self) -> None:
        while not self._stopping and self.proc is not None:
            code = await self.proc.wait()
            if self._stopping or code == 0:
                return
            await asyncio.sleep(self.restart_delay)
            if not self._stopping:
                await self._spawn()

    async def stop(self) -> None:
        self._stopping = True
        proc = self.proc
        if proc is not None and proc.returncode is None:
            proc.terminate()
            try:
                await asyncio.wait_for(proc.wait(), 5)
            except TimeoutError:
                proc.kill()
                await proc.wait()
        if self._watch:
            self._watch.cancel()
