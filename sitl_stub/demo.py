"""`acw sitl --demo`: every vehicle flies small rounds by itself, so the state table moves.

Only for the README's first demo (before a GCS and companions are running): each vehicle
takes off, flies a square around its start, returns home (RTL), lands, recharges on its pad
and starts again. It drives the SimVehicle directly, the way commands would.
"""

from __future__ import annotations

import asyncio

from sitl_stub.px4 import Mode
from sitl_stub.server import Stub
from sitl_stub.vehicle import SimVehicle


async def _rounds(stub: Stub, v: SimVehicle, k: int) -> None:
    side = 3.0 + k % 3
    height = 3.0 + k % 4
    await stub.run_for(2.0 * k)  # staggered starts
    while True:
        await stub.wait_until(lambda: not v.in_air and not v.dead, timeout=None)
        if v.level < 0.5:  # recharge on the pad first
            await stub.wait_until(lambda: v.level >= 0.95 or v.dead, timeout=None)
        if v.arm(stub.sim_time) != 0 or v.takeoff(height) != 0:
            await stub.run_for(10.0)
            continue
        await stub.wait_until(lambda: v.mode is not Mode.TAKEOFF, timeout=None)
        x0, y0 = v.home[0], v.home[1]
        for dx, dy in ((side, 0), (side, side), (0, side), (0, 0)):
            if v.reposition((x0 + dx, y0 + dy, height), None) != 0:
                break
            # The lambda is awaited within this iteration, so the loop variables are current.
            await stub.wait_until(lambda: v.mode is not Mode.HOLD or v.dead or  # noqa: B023
                                  abs(v.pos[0] - x0 - dx) + abs(v.pos[1] - y0 - dy) < 0.05, timeout=None)  # noqa: B023
        v.rtl()
        await stub.wait_until(lambda: not v.armed, timeout=None)
        await stub.run_for(5.0)


async def fly_demo(stub: Stub) -> None:
    await asyncio.gather(*(_rounds(stub, v, k) for k, v in enumerate(stub.vehicles)))
