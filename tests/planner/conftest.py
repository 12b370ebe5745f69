"""Helpers for the planner tests: load the thesis scene snapshots shipped in missions/."""

from __future__ import annotations

from pathlib import Path

import pytest

from acw import paths

SNAPSHOTS = paths.MISSIONS_DIR / "snapshots"


@pytest.fixture(scope="session")
def load_scene():
    from gcs.plan_cli import load_snapshot

    def load(name: str):
        return load_snapshot(SNAPSHOTS / f"{name}.yaml")

    return load


def scene_path(name: str) -> Path:
    return SNAPSHOTS / f"{name}.yaml"
