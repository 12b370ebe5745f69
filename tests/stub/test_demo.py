"""`acw sitl --demo`: the vehicles fly rounds by themselves (the README's first demo)."""

from __future__ import annotations

import asyncio

import pytest
from stubkit import running_stub

from sitl_stub.demo import fly_demo

pytestmark = pytest.mark.timeout(60)


async def test_demo_flies_rounds(world, fleet):
    async with running_stub(world, fleet, key=None, speedup=40) as stub:
        demo = asyncio.create_task(fly_demo(stub))
        try:
            await stub.wait_until(lambda: sum(e["event"] == "landed" for e in stub.journal.events) >= len(fleet.vehicles), 30)
        finally:
            demo.cancel()
        kinds = [e["event"] for e in stub.journal.events]
        assert kinds.count("takeoff") >= len(fleet.vehicles)
        assert not any(v.dead for v in stub.vehicles)
