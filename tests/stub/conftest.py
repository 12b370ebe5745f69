"""Fixtures of the stub's tests; helpers live in stubkit.py."""

from __future__ import annotations

import pytest
from stubkit import GcsSocket


@pytest.fixture
def key(key_file) -> bytes:
    return key_file.read_bytes()


@pytest.fixture
async def gcs(fleet, key):
    g = await GcsSocket.open(fleet.gcs_port, key)
    yield g
    g.close()
