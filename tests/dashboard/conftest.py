"""Dashboard test helpers: an app factory over any source, and the screen as text."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from fake_source import FakeSource  # noqa: E402

from console.dashboard.app import DashboardApp  # noqa: E402


@pytest.fixture
def fake() -> FakeSource:
    return FakeSource()


@pytest.fixture
def make_app(world):
    def make(source, **kw) -> DashboardApp:
        kw.setdefault("poll_interval", 0.2)
        kw.setdefault("timeout", 0.5)
        return DashboardApp(source, world, **kw)
    return make
