"""Who stands on which pad (docs/stub.md, "Pads"): the stub's own report — `Stub.pads()`, the
pads line of the status table, and `pad_arrived` / `pad_left` / `pad_shared` journal events —
while a pymavlink GCS flies a vehicle from its pad onto another vehicle's pad over real UDP.
Nothing of it goes into PX4's messages."""

from __future__ import annotations

import io
import math

import pytest
from pymavlink.dialects.v20 import common as M
from stubkit import running_stub

from acw.journal import read_records
from sitl_stub.console import pad_line

pytestmark = pytest.mark.timeout(60)


def pad_events(stub, since: int = 0) -> list[dict]:
    return [e for e in stub.journal.events[since:] if e["event"] in ("pad_arrived", "pad_left", "pad_shared")]


async def _fly_onto(gcs, stub, world, v, target: tuple[float, float, float]) -> None:
    """Take off, DO_REPOSITION (COMMAND_INT, frame 5) over `target`, land there."""
    nan = float("nan")
    assert await gcs.command(v, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
    assert await gcs.command(v, M.MAV_CMD_NAV_TAKEOFF, nan, 0, 0, nan, nan, nan, nan) == M.MAV_RESULT_ACCEPTED
    sim = stub.vehicle(v.id)
    await stub.wait_until(lambda: sim.in_air and sim.z > 2.0, 10)
    lat, lon, amsl = world.origin.to_geodetic((target[0], target[1], 3.0))
    gcs.drain()
    gcs.send(gcs.tx.command_int_encode(v.sysid, 1, M.MAV_FRAME_GLOBAL_INT, M.MAV_CMD_DO_REPOSITION,
                                       0, 0, -1, 1, 0, nan, int(lat * 1e7), int(lon * 1e7), amsl), v)
    ack = await gcs.wait_for(lambda m: m.get_type() == "COMMAND_ACK" and m.command == M.MAV_CMD_DO_REPOSITION)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    await stub.wait_until(lambda: math.hypot(sim.pos[0] - target[0], sim.pos[1] - target[1]) < 0.1, 20)
    assert await gcs.command(v, M.MAV_CMD_NAV_LAND, 0, 0, 0, nan, nan, nan, nan) == M.MAV_RESULT_ACCEPTED
    await stub.wait_until(lambda: not sim.in_air, 20)


async def test_the_pads_report_who_stands_where_and_a_shared_pad(world, fleet, key, gcs, tmp_path):
    journal = tmp_path / "stub.jsonl"
    async with running_stub(world, fleet, key=key, vehicles=2, boot_ready=0.0, journal=journal) as stub:
        a, b = fleet.vehicles[0], fleet.vehicles[1]  # on charging_station_1 and charging_station_2
        pad_a, pad_b = a.start_place, b.start_place
        # From the start, each vehicle on its pad, every other pad free.
        await stub.wait_until(lambda: len(pad_events(stub)) >= 2, 5)
        assert {(e["vehicle"], e["pad"], tuple(e["occupants"])) for e in pad_events(stub)} == {
            (a.id, pad_a, (a.id,)), (b.id, pad_b, (b.id,))}
        pads = stub.pads()
        assert set(pads) == set(world.charging_pads)
        assert [v.id for v in pads[pad_a]] == [a.id] and [v.id for v in pads[pad_b]] == [b.id]
        assert all(pads[p] == [] for p in pads if p not in (pad_a, pad_b))
        assert f"{pad_a} {a.id}({a.sysid})" in pad_line(pads) and "SHARED" not in pad_line(pads)

        # b leaves its pad and lands on a's, where a stands: visible as two on one pad.
        mark = len(stub.journal.events)
        await _fly_onto(gcs, stub, world, b, world.charging_pads[pad_a])
        left, arrived, shared = pad_events(stub, mark)
        assert (left["event"], left["vehicle"], left["pad"], left["occupants"]) == ("pad_left", b.id, pad_b, [])
        assert (arrived["event"], arrived["vehicle"], arrived["pad"], arrived["sysid"]) == (
            "pad_arrived", b.id, pad_a, b.sysid)
        assert arrived["occupants"] == [a.id, b.id]
        assert shared == {**shared, "event": "pad_shared", "pad": pad_a, "occupants": [a.id, b.id],
                          "sysids": [a.sysid, b.sysid]}
        assert [v.id for v in stub.pads()[pad_a]] == [a.id, b.id] and stub.pads()[pad_b] == []
        out = io.StringIO()
        stub.print_status(out)
        assert f"{pad_a} {a.id}({a.sysid}), {b.id}({b.sysid}) SHARED" in out.getvalue()
        assert f"{pad_b} free" in out.getvalue()

        # Off again: a alone on its pad.
        mark = len(stub.journal.events)
        assert await gcs.command(b, M.MAV_CMD_COMPONENT_ARM_DISARM, 1) == M.MAV_RESULT_ACCEPTED
        assert await gcs.command(b, M.MAV_CMD_NAV_TAKEOFF, *[float("nan")] * 7) == M.MAV_RESULT_ACCEPTED
        await stub.wait_until(lambda: stub.vehicle(b.id).in_air, 10)
        (left,) = pad_events(stub, mark)
        assert (left["event"], left["pad"], left["occupants"]) == ("pad_left", pad_a, [a.id])
    # The same records in the journal file, stamped as every stub record.
    kinds = [r["event"] for r in read_records(journal) if r["event"].startswith("pad_")]
    assert kinds.count("pad_shared") == 1 and kinds.count("pad_arrived") == 3 and kinds.count("pad_left") == 2
    assert all(r["proc"] == "sitl" for r in read_records(journal, "pad_shared"))


async def test_a_vehicle_beside_a_pad_is_not_on_it_until_the_pad_grows(world, fleet, key):
    """Standing on a pad is landed within SIM_BAT_PAD_R of it (where the stub charges); a
    change of that radius re-decides it at once."""
    async with running_stub(world, fleet, key=key, vehicles=1) as stub:
        sim = stub.vehicle(fleet.vehicles[0].id)
        pad = fleet.vehicles[0].start_place
        await stub.wait_until(lambda: last(stub).get("event") == "pad_arrived", 5)
        sim.pos[0] += 0.8  # as if it had touched down 0.8 m off the centre
        sim.set_param("SIM_BAT_PAD_R", 0.5)
        assert stub.pads()[pad] == []
        await stub.wait_until(lambda: last(stub).get("event") == "pad_left", 5)
        assert last(stub)["occupants"] == []
        sim.set_param("SIM_BAT_PAD_R", 1.0)
        assert stub.pads()[pad] == [sim]
        await stub.wait_until(lambda: last(stub).get("event") == "pad_arrived", 5)
        assert last(stub)["occupants"] == [sim.id]


def last(stub) -> dict:
    got = pad_events(stub)
    return got[-1] if got else {}
