"""Shared fixtures. Every test that opens sockets takes its ports from `port_offset`, so
test modules (and parallel runs on one machine) never fight over PX4's fixed ports."""

from __future__ import annotations

import random
import socket
from pathlib import Path

import pytest

from acw.config import Fleet, World, load_fleet, load_planner, load_world, with_port_offset

_used: set[int] = set()


def _ports_free(offset: int) -> bool:
    # The ports a run with up to 20 vehicles binds: GCS, API 14540+i, stub 14580+i and 18570+i.
    # A set: 14550 is also API port 14540 + 10, and binding it twice would always fail.
    ports = sorted({14550 + offset} | {b + i + offset for b in (14540, 14580, 18570) for i in range(20)})
    socks = []
    try:
        for p in ports:
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            socks.append(s)
            s.bind(("127.0.0.1", p))
        return True
    except OSError:
        return False
    finally:
        for s in socks:
            s.close()


def allocate_port_offset() -> int:
    """A port offset (multiple of 100, 1000..14000) whose ports are free right now."""
    candidates = [o for o in range(1000, 14001, 100) if o not in _used]
    random.shuffle(candidates)
    for off in candidates:
        if _ports_free(off):
            _used.add(off)
            return off
    raise RuntimeError("no free port range for the test")


@pytest.fixture
def port_offset() -> int:
    return allocate_port_offset()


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
