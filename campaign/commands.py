"""The command lines a run starts: `acw sitl`, `acw gcs`, `acw agent` with the run's files.

One place that knows the other commands' options. The processes are started as
`python -m acw_cli …` by name, so the campaign package does not import the dispatcher
that sits above it.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path


def _acw() -> list[str]:
    return [sys.executable, "-m", "acw_cli"]


def _opts(pairs: list[tuple[str, object]]) -> list[str]:
    """Option pairs as argv: None and False leave the option out, True is a bare flag."""
    out: list[str] = []
    for opt, value in pairs:
        if value is None or value is False:
            continue
        out.append(opt)
        if value is not True:
            out.append(str(value))
    return out


@dataclass
class RunFiles:
    """Where a run keeps its inputs and every process's artefacts."""

    root: Path

    @property
    def logs(self) -> Path:
        return self.root / "logs"

    @property
    def journals(self) -> Path:
        return self.root / "journals"

    @property
    def fleet(self) -> Path:
        return self.root / "fleet.yaml"

    @property
    def planner(self) -> Path:
        """The planner config with a scenario's `flight:` override (only for such scenarios)."""
        return self.root / "planner.yaml"

    @property
    def key(self) -> Path:
        return self.root / "signing.key"

    @property
    def db(self) -> Path:
        return self.root / "gcs.db"

    @property
    def tlog(self) -> Path:
        return self.root / "gcs.tlog"

    def journal(self, name: str) -> Path:
        return self.journals / f"{name}.jsonl"

    def log(self, name: str) -> Path:
        return self.logs / f"{name}.log"

    def make(self) -> None:
        for d in (self.root, self.logs, self.journals):
            d.mkdir(parents=True, exist_ok=True)


def stub_argv(files: RunFiles, world: Path, planner: Path, speedup: float, outs: list[str],
              key: bool = True) -> list[str]:
    pairs: list[tuple[str, object]] = [
        ("--world", world), ("--fleet", files.fleet), ("--planner-config", planner), ("--speedup", speedup),
        ("--journal", files.journal("stub")), ("--key", files.key if key else None), ("--quiet", True),
    ]
    argv = _acw() + ["sitl"] + _opts(pairs)
    for o in outs:
        argv += ["--out", o]
    return argv


def gcs_argv(files: RunFiles, world: Path, planner: Path, speedup: float, policy: str,
             auto_permit: float | None) -> list[str]:
    pairs: list[tuple[str, object]] = [
        ("--world", world), ("--fleet", files.fleet), ("--planner-config", planner), ("--db", files.db),
        ("--policy", policy), ("--speedup", speedup), ("--key", files.key), ("--journal", files.journal("gcs")),
        ("--tlog", files.tlog), ("--auto-permit", auto_permit),
    ]
    return _acw() + ["gcs"] + _opts(pairs)


def agent_argv(files: RunFiles, agent: str, world: Path, planner: Path, speedup: float, gcs_port: int) -> list[str]:
    pairs: list[tuple[str, object]] = [
        ("--id", agent), ("--world", world), ("--fleet", files.fleet), ("--planner-config", planner),
        ("--gcs", f"127.0.0.1:{gcs_port}"), ("--speedup", speedup), ("--key", files.key),
        ("--journal", files.journal(agent)), ("--bt-log", files.journals / f"{agent}.bt.log"),
        ("--tlog", files.root / f"{agent}.tlog"),
    ]
    return _acw() + ["agent"] + _opts(pairs)
