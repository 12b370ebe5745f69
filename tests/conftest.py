"""Shared fixtures. Every test that opens sockets takes its ports from `port_offset`, so
test modules (and parallel runs on one machine) never fight over PX4's fixed ports."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import pytest

from acw.config import Fleet, load_fleet, load_planner, load_world, with_port_offset
from acw.world import World
from campaign.ports import PortLease, lease

# Offsets are leased through campaign.ports, the scheme campaigns use: a lock file per
# offset keeps parallel test runs and campaigns from picking the same range.
_session_leases: list[PortLease] = []


def allocate_port_offset() -> int:
    """A port offset held until the test session ends (for module-scoped fixtures)."""
    got = lease(20)
    _session_leases.append(got)
    return got.offset


@pytest.fixture
def port_offset() -> Iterator[int]:
    """A port offset whose ports for 20 vehicles are free, held for one test."""
    got = lease(20)
    try:
        yield got.offset
    finally:
        got.release()


@pytest.fixture(scope="session")
def world() -> World:
    return load_world()


@pytest.fixture(scope="session")
def planner_config():
    return load_planner()


@pytest.fixture
def fleet(world: World, port_offset: int) -> Fleet:
    return with_port_offset(load_fleet(world=world), port_offset)


@pytest.fixture
def key_file(tmp_path: Path) -> Path:
    from acw.link.keys import generate_key

    return generate_key(tmp_path / "signing.key")
