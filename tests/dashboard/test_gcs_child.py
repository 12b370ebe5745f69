"""`acw dashboard --start-gcs`: the GCS the dashboard owns comes back after a crash, on the
same database, and stops with the dashboard."""

from __future__ import annotations

import asyncio
import os
import signal

import yaml

from acw import paths
from acw.config import fleet_to_dict
from console.dashboard.gcs_child import GcsChild
from console.dashboard.gcs_source import GcsSource
from console.dashboard.source import SourceError


async def _status(source: GcsSource, timeout: float = 20.0):
    loop = asyncio.get_running_loop()
    end = loop.time() + timeout
    while True:
        try:
            return await source.status()
        except SourceError:
            if loop.time() > end:
                raise
            await asyncio.sleep(0.2)


async def test_started_gcs_is_restarted_after_a_crash(tmp_path, fleet, key_file):
    fleet_file = tmp_path / "fleet.yaml"
    fleet_file.write_text(yaml.safe_dump(fleet_to_dict(fleet)))
    child = GcsChild(paths.DEFAULT_WORLD, fleet_file, fleet.gcs_port, db=tmp_path / "gcs.db", key_path=key_file,
                     restart_delay=0.2)
    source = GcsSource("127.0.0.1", fleet.gcs_port, key=key_file, timeout=1.0)
    await child.start()
    try:
        await _status(source)
        answer = await source.add_task({"id": "kept", "type": "inspect", "waypoints": [[1, 1, 2]]})
        assert answer.result == "accepted", answer
        os.killpg(child.proc.pid, signal.SIGKILL)
        await asyncio.sleep(0.5)
        snap = await _status(source)
        assert child.starts == 2
        assert snap.task("kept") is not None  # same database
    finally:
        await source.close()
        await child.stop()
    assert child.proc.returncode is not None
