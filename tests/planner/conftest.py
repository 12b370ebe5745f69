"""Helpers for the planner tests: load the thesis scene snapshots shipped in missions/."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from acw import paths

# The tests share benchmarks/exhaustive.py and benchmarks/planner_instances.py: make the
# source tree importable however pytest was started (`pytest`, `python -m pytest`).
if str(paths.ROOT) not in sys.path:
    sys.path.insert(0, str(paths.ROOT))

SNAPSHOTS = paths.MISSIONS_DIR / "snapshots"


@pytest.fixture(scope="session")
def load_scene():
    from gcs.plan_cli import load_snapshot

    def load(name: str):
        return load_snapshot(SNAPSHOTS / f"{name}.yaml")

    return load


def scene_path(name: str) -> Path:
    return SNAPSHOTS / f"{name}.yaml"
