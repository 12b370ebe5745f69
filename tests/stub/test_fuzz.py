"""Fuzz: thousands of random and mutated datagrams at every port of a running stub.

Vehicle 2 gets everything, including well-formed commands, parameters and setpoints with
NaN, infinite and out-of-range values addressed to it; vehicle 1 gets garbage, mutations
and frames for another system, while MAVSDK flies it. The stub must not crash, must keep
every handler error-free, and must keep serving both vehicles afterwards.
"""

from __future__ import annotations

import asyncio
import math
import random

import pytest
from pymavlink.dialects.v20 import common as M
from stubkit import GcsSocket, mavsdk_drone, running_stub

from acw.link.signing import Signer
from acw.simctl import ParamClient
from sitl_stub.commands import HANDLERS
from sitl_stub.params import Params

pytestmark = pytest.mark.timeout(120)

PER_PORT = 2500
WEIRD = [float("nan"), float("inf"), -float("inf"), 0.0, -1.0, 1.0, 1e38, -1e38, 21196.0, 3.4e38]
NAMES = Params().names() + ["", "X" * 16, "SIM_", "MIS_TAKEOFF_AL", "\x00\xff"]


def _num(rng: random.Random) -> float:
    return rng.choice(WEIRD) if rng.random() < 0.5 else rng.uniform(-1e4, 1e4)


def _i32(rng: random.Random) -> int:
    return rng.choice([0, -1, 2**31 - 1, -(2**31), rng.randint(-(2**31), 2**31 - 1)])


def random_message(rng: random.Random, target: int):
    """A well-formed message of a kind the stub handles, with hostile field values."""
    cmds = list(HANDLERS) + [rng.randint(0, 65535), 0, 65535]
    k = rng.randrange(9)
    if k == 0:
        return M.MAVLink_command_long_message(target, rng.choice([0, 1, 191]), rng.choice(cmds), rng.randint(0, 255),
                                              *[_num(rng) for _ in range(7)])
    if k == 1:
        return M.MAVLink_command_int_message(target, rng.choice([0, 1]), rng.randint(0, 21), rng.choice(cmds), 0, 0,
                                             *[_num(rng) for _ in range(4)], _i32(rng), _i32(rng), _num(rng))
    if k == 2:
        name = rng.choice(NAMES).encode("latin-1")[:16]
        return M.MAVLink_param_set_message(target, 1, name, _num(rng), rng.randint(0, 10))
    if k == 3:
        return M.MAVLink_param_request_read_message(target, 1, rng.choice(NAMES).encode("latin-1")[:16],
                                                    rng.choice([-1, 0, 5, 1000, 32767, -32768]))
    if k == 4:
        return M.MAVLink_set_position_target_local_ned_message(
            0, target, 1, rng.randint(0, 21), rng.randint(0, 65535), *[_num(rng) for _ in range(11)])
    if k == 5:
        return M.MAVLink_set_position_target_global_int_message(
            0, target, 1, rng.randint(0, 21), rng.randint(0, 65535), _i32(rng), _i32(rng), *[_num(rng) for _ in range(9)])
    if k == 6:
        return M.MAVLink_param_request_list_message(target, 1)
    if k == 7:
        return M.MAVLink_mission_request_list_message(target, 1, rng.randint(0, 255))
    return M.MAVLink_timesync_message(rng.randint(0, 2**63 - 1) if rng.random() < 0.5 else 0, rng.randint(-(2**63), 2**63 - 1))


def mutate(rng: random.Random, frame: bytes) -> bytes:
    b = bytearray(frame)
    op = rng.randrange(7)
    if op == 0 and b:
        for _ in range(rng.randint(1, 4)):
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
    elif op == 1:
        b = b[: rng.randrange(len(b) + 1)]
    elif op == 2:
        b += bytes(rng.randrange(256) for _ in range(rng.randint(1, 40)))
    elif op == 3 and len(b) > 2:
        b[1] = rng.randrange(256)  # payload length lies
    elif op == 4 and len(b) > 2:
        b[2] |= 0x01 if rng.random() < 0.5 else rng.randrange(256)  # claims to be signed, or junk flags
    elif op == 5:
        b = b + b  # two frames (one datagram)
    else:
        b[7:10] = bytes(rng.randrange(256) for _ in range(3))  # unknown message id
    return bytes(b)


def datagrams(rng: random.Random, n: int, target: int, key: bytes) -> list[bytes]:
    plain = M.MAVLink(None, rng.randint(1, 254), rng.randint(0, 255))
    signed = M.MAVLink(None, 255, 190)
    Signer(key).setup(signed, 99)
    wrong = M.MAVLink(None, 255, 190)
    Signer(bytes(32)).setup(wrong, 98)
    out = []
    for _ in range(n):
        r = rng.random()
        if r < 0.25:
            head = rng.choice([b"", b"\xfd", b"\xfe"])
            out.append(head + bytes(rng.randrange(256) for _ in range(rng.randint(0, 280))))
            continue
        mav = rng.choice([plain, plain, signed, wrong])
        try:
            frame = random_message(rng, target).pack(mav, force_mavlink1=rng.random() < 0.1)
        except Exception:  # pymavlink refuses some hostile values itself: fine, skip
            continue
        out.append(frame if r < 0.55 else mutate(rng, frame))
    return out


async def blast(sock_transport, data: list[bytes], port: int) -> None:
    for d in data:
        sock_transport.sendto(d, ("127.0.0.1", port))
        # asyncio reads one datagram per socket per loop turn: pace so the kernel buffer
        # does not drop most of them (the stub must see them to be tested by them).
        await asyncio.sleep(0)


async def test_fuzz_every_port_while_mavsdk_flies(world, fleet, key, gcs):
    rng = random.Random(20261212)
    async with running_stub(world, fleet, key=key, vehicles=2, speedup=10) as stub:
        v1, v2 = fleet.vehicles[0], fleet.vehicles[1]
        async with mavsdk_drone(v1) as d:
            await d.first(d.telemetry.subscribe_health_all_ok)
            # PX4 reports its boot-time arming checks through events, which the stub does not
            # send: wait for them here as a client would retry a TEMPORARILY_REJECTED arming.
            await stub.wait_until(stub.vehicle(v1.id).ready, 30)
            await d.action.arm()
            await d.action.takeoff()
            await d.first(d.telemetry.subscribe_in_air)
            # The GCS locks both vehicles' GCS links (PX4 partner locking) before the fuzzer,
            # which sends from another port, starts.
            for v in (v1, v2):
                gcs.send(gcs.tx.heartbeat_encode(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0), v)
            await stub.wait_until(lambda: all(stub.link(v.id, "gcs").partner for v in (v1, v2)), 5)
            fuzzer = await GcsSocket.open(0, None)
            try:
                jobs = []
                for v, target in ((v1, 99), (v2, v2.sysid)):
                    for port in (v.stub_gcs_port, v.stub_api_port):
                        jobs.append(blast(fuzzer.transport, datagrams(rng, PER_PORT, target, key), port))
                await asyncio.gather(*jobs)
                await stub.run_for(1.0)
            finally:
                fuzzer.close()

            assert stub._task is not None and not stub._task.done() and stub.errors == 0
            received = 0
            for v in (v1, v2):
                for name in ("gcs", "api"):
                    s = stub.link(v.id, name).stats
                    assert s.errors == 0, (v.id, name, s)
                    received += s.rx_datagrams
            assert received > 3 * PER_PORT  # most datagrams really reached the stub
            gcs_stats = stub.link(v1.id, "gcs").stats
            assert gcs_stats.rx_rejected > 100 and gcs_stats.rx_bad > 100

            # Vehicle 1 kept flying for MAVSDK: command, param and telemetry round trips.
            lat, lon, alt = world.origin.to_geodetic((-6.0, 12.0, 4.0))
            # DO_REPOSITION in MAV_FRAME_GLOBAL_INT, as current PX4 takes it (MAVSDK's
            # goto_location sends frame 0, which PX4 and the stub refuse).
            gcs.send(gcs.tx.command_int_encode(v1.sysid, 1, M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_DO_REPOSITION, 0, 0,
                                               -1, 1, 0, float("nan"), round(lat * 1e7), round(lon * 1e7), alt), v1)
            # (The fuzzer's signed DO_REPOSITIONs were answered to this partner too: wait for ours.)
            await gcs.wait_for(lambda m: m.get_type() == "COMMAND_ACK" and m.command == M.MAV_CMD_DO_REPOSITION
                               and m.result == M.MAV_RESULT_ACCEPTED, 5)
            sim1 = stub.vehicle(v1.id)
            await stub.wait_until(lambda: math.dist(sim1.pos, (-6.0, 12.0, 4.0)) < 0.05, 30)
            assert await d.action.get_takeoff_altitude() == pytest.approx(2.5)
            await d.action.land()
            await d.first(d.telemetry.subscribe_in_air, lambda a: not a, 30)

        # Vehicle 2 took hostile but well-formed traffic: put its faults back, then it still serves.
        async with ParamClient(key) as ctl:
            for name, value in (("SIM_LINK_CUT", 0), ("SIM_PKT_LOSS", 0), ("SIM_LATENCY_MS", 0), ("SIM_LINK_MASK", 3)):
                await ctl.set(v2, name, value)
            assert await ctl.get(v2, "MIS_TAKEOFF_ALT") > 0
        assert stub.link(v2.id, "gcs").partner == stub.link(v1.id, "gcs").partner  # not hijacked
        assert await gcs.command(v2, M.MAV_CMD_REQUEST_MESSAGE, 148) == M.MAV_RESULT_ACCEPTED
        # The fuzz may have switched streams off (SET_MESSAGE_INTERVAL -1), as PX4 allows: reset one.
        assert await gcs.command(v2, M.MAV_CMD_SET_MESSAGE_INTERVAL, 0, 0) == M.MAV_RESULT_ACCEPTED
        await gcs.wait_for(lambda m: m.get_type() == "HEARTBEAT" and m.get_srcSystem() == v2.sysid, 5)
