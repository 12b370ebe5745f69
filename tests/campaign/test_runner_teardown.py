"""A start-up that fails half-way: the runner still closes what it opened and writes the report."""

from __future__ import annotations

from pathlib import Path

import pytest

from acw import paths
from campaign import runner as runner_module
from campaign.netem import Relay
from campaign.runner import Runner, RunOptions
from campaign.scenario import load_scenario


async def test_startup_failing_half_way_is_torn_down(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    async def refuse(self: Relay, agent: str) -> int:
        raise OSError(f"no port for {agent}")

    # The telemetry listener is bound by then; no process has been started yet.
    monkeypatch.setattr(Relay, "add", refuse)
    released: list[int] = []
    real_lease = runner_module.lease

    def watched_lease(vehicles: int, preferred: int | None = None) -> runner_module.PortLease:
        held = real_lease(vehicles, preferred)
        real_release = held.release

        def release() -> None:
            released.append(held.offset)
            real_release()

        held.release = release  # type: ignore[method-assign]
        return held

    monkeypatch.setattr(runner_module, "lease", watched_lease)
    sc = load_scenario(paths.MISSIONS_DIR / "phase1_nominal.yaml")
    runner = Runner(sc, RunOptions(report_dir=tmp_path / "run", progress=None))
    result = await runner.run()

    assert result.verdict == "fail" and result.error.startswith("OSError: no port for")
    assert released == [result.port_offset]
    assert runner._rig is not None and runner._rig.telemetry.transport is not None
    assert runner._rig.telemetry.transport.is_closing()
    assert not runner.sup.procs or not any(m.running for m in runner.sup.procs.values())
    assert (tmp_path / "run" / "report.md").is_file()
    assert all(s.verdict == "skipped" for s in result.steps)
