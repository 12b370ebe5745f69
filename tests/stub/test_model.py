"""The stub's pure parts, without sockets: flight model, battery faker, failsafes, params,
streams and PX4 mode encoding (the signing it uses is acw.link.signing, tested in tests/link)."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from acw.energy import EnergyModel
from acw.px4 import RESULT_UNSUPPORTED_MAV_FRAME
from acw.px4 import decode as decode_custom_mode
from sitl_stub import kinematics
from sitl_stub.commands import HANDLERS
from sitl_stub.params import BAT_ANY_LANDED, BAT_NEVER, BAT_STATIC, ParamError, Params
from sitl_stub.profile import V1_15
from sitl_stub.px4 import Mode
from sitl_stub.streams import Streams
from sitl_stub.vehicle import IN_AIR, LANDING, ON_GROUND, TAKING_OFF, Setpoint, SimVehicle

DT = 0.02


def run(v: SimVehicle, seconds: float, t0: float = 0.0) -> float:
    t = t0
    for _ in range(int(round(seconds / DT))):
        t += DT
        v.step(DT, t)
    return t


def flying(world, alt: float = 5.0) -> tuple[SimVehicle, float]:
    v = SimVehicle("uav_1", 1, world.charging_pads["charging_station_1"], world)
    assert v.arm(0.0) == 0
    assert v.takeoff(alt) == 0
    t = run(v, alt / v.params["MPC_Z_VEL_MAX_UP"] + 3)
    assert v.mode is Mode.HOLD and v.landed_state == IN_AIR
    return v, t


# ---------------------------------------------------------------- PX4 modes


def test_custom_mode_is_main_shl16_sub_shl24():
    assert Mode.HOLD.custom_mode == (4 << 16) | (3 << 24)
    assert Mode.OFFBOARD.custom_mode == 6 << 16
    for m in Mode:
        assert Mode.from_main_sub(*decode_custom_mode(m.custom_mode)) is m
    assert Mode.from_main_sub(3, 0) is None  # POSCTL: needs RC, not simulated


# ---------------------------------------------------------------- kinematics


@settings(max_examples=60, deadline=None)
@given(st.floats(-50, 50), st.floats(-50, 50), st.floats(0.5, 10), st.floats(0.5, 5))
def test_point_mass_reaches_target_within_limits(tx, ty, vmax, acc):
    pos, vel = (0.0, 0.0), (0.0, 0.0)
    peak = 0.0
    for _ in range(20000):
        prev = vel
        pos, vel = kinematics.approach_xy(pos, vel, (tx, ty), DT, vmax, acc)
        peak = max(peak, math.hypot(*vel))
        dv = math.hypot(vel[0] - prev[0], vel[1] - prev[1])
        assert dv <= acc * DT + 1e-9 or vel == (0.0, 0.0)
        if pos == (tx, ty):
            break
    assert pos == (tx, ty) and vel == (0.0, 0.0)
    assert peak <= vmax + 1e-9


def test_vertical_speed_limits():
    z, vz = 0.0, 0.0
    for _ in range(1000):
        z, vz = kinematics.approach_z(z, vz, 10.0, DT, 1.0, 0.5, 4.0)
        assert vz <= 1.0 + 1e-9
    assert z == 10.0
    for _ in range(3000):
        z, vz = kinematics.approach_z(z, vz, 0.0, DT, 1.0, 0.5, 4.0)
        assert vz >= -0.5 - 1e-9
    assert z == 0.0


# ---------------------------------------------------------------- flight states


def test_takeoff_hold_reposition_land(world):
    old = SimVehicle("uav_1", 1, (0.0, 0.0, 0.0), world, profile=V1_15)
    assert old.takeoff(3.0) == 2 and old.reposition((1.0, 0.0, None), None) == 2  # v1.15: DENIED disarmed
    v = SimVehicle("uav_1", 1, (0.0, 0.0, 0.0), world)
    assert v.reposition((1.0, 0.0, None), None) == 0 and v.mode is Mode.HOLD  # current PX4: taken, nothing moves
    assert v.takeoff(3.0) == 0 and v.mode is Mode.TAKEOFF  # current PX4: Takeoff mode while disarmed
    run(v, 1.0)
    assert v.z == 0.0 and v.landed_state == ON_GROUND
    assert v.arm(0.0) == 0 and v.arm(0.0) == 0  # idempotent
    assert v.takeoff(3.0) == 0
    v.step(DT, DT)
    assert v.landed_state == TAKING_OFF and v.mode is Mode.TAKEOFF
    t = run(v, 6.0)
    assert v.mode is Mode.HOLD and v.landed_state == IN_AIR and abs(v.z - 3.0) < 0.06
    assert v.reposition((10.0, 0.0, None), None) == 0
    t = run(v, 8.0, t)
    assert math.dist(v.pos, (10.0, 0.0, 3.0)) < 0.06
    assert v.disarm() == 2  # not while flying
    assert v.land() == 0
    t = run(v, 6.0, t)
    assert v.landed_state == ON_GROUND and v.z == 0.0
    t = run(v, v.params["COM_DISARM_LAND"] + 0.1, t)
    assert not v.armed  # PX4's auto-disarm after landing
    assert v.mode is Mode.HOLD  # current PX4: Hold again once landed and disarmed


@pytest.mark.parametrize("switch", ["reposition", "hold", "offboard", "rtl"])
def test_leaving_takeoff_below_its_altitude_is_in_air(world, switch):
    """PX4 reports TAKEOFF only while the takeoff mode flies: a companion that repositions or
    goes offboard before MIS_TAKEOFF_ALT sees IN_AIR, not "taking off" for ever."""
    v = SimVehicle("uav_1", 1, (0.0, 0.0, 0.0), world)
    assert v.arm(0.0) == 0 and v.takeoff(10.0) == 0
    t = run(v, 1.0)
    assert v.landed_state == TAKING_OFF and 0.5 < v.z < 9.0
    if switch == "reposition":
        assert v.reposition((5.0, 0.0, None), None) == 0
    elif switch == "hold":
        assert v.hold() == 0
    elif switch == "offboard":
        v.offboard_setpoint(Setpoint((0.0, 0.0, 4.0), (None, None, None), t))
        assert v.offboard(t) == 0
    else:
        assert v.rtl() == 0
    t += DT
    v.offboard_setpoint(Setpoint((0.0, 0.0, 4.0), (None, None, None), t))
    v.step(DT, t)
    assert v.mode is not Mode.TAKEOFF and v.landed_state == IN_AIR
    run(v, 5.0, t)
    assert v.landed_state == (ON_GROUND if switch == "rtl" else IN_AIR)  # RTL from above home lands


def test_rtl_returns_home_and_lands(world):
    v, t = flying(world)
    v.reposition((5.0, 5.0, 4.0), None)
    t = run(v, 15, t)
    assert v.rtl() == 0 and v.rtl() == 0
    t = run(v, 60, t)
    assert v.landed_state == ON_GROUND and math.dist(v.pos, v.home) < 0.05
    assert not v.armed


def test_offboard_needs_setpoints_and_fails_over_to_hold(world):
    v, t = flying(world)
    assert v.offboard(t) == 1  # TEMPORARILY_REJECTED: no setpoint yet
    v.offboard_setpoint(Setpoint((-10.0, 15.0, 4.0), (None, None, None), t))
    assert v.offboard(t) == 0 and v.mode is Mode.OFFBOARD
    for _ in range(100):  # keep streaming for 2 s
        t += DT
        v.offboard_setpoint(Setpoint((-10.0, 15.0, 4.0), (None, None, None), t))
        v.step(DT, t)
    assert v.mode is Mode.OFFBOARD
    t = run(v, v.params["COM_OF_LOSS_T"] + 0.1, t)  # setpoints stop
    assert v.mode is Mode.HOLD
    assert any(e["event"] == "offboard_lost" for e in v.events)


def test_offboard_velocity_and_lift_off(world):
    v = SimVehicle("uav_1", 1, (0.0, 0.0, 0.0), world)
    v.arm(0.0)
    t = 0.0
    v.offboard_setpoint(Setpoint((None, None, None), (1.0, 0.0, 1.0), t))
    assert v.offboard(t) == 0
    for _ in range(150):
        t += DT
        v.offboard_setpoint(Setpoint((None, None, None), (1.0, 0.0, 1.0), t))
        v.step(DT, t)
    assert v.landed_state == IN_AIR and v.pos[0] > 2.0 and v.z > 2.0


# ---------------------------------------------------------------- battery faker


def test_drain_in_air_matches_the_energy_model(world):
    e = EnergyModel()
    v, t = flying(world, 5.0)
    start_level, start = v.level, list(v.pos)
    v.reposition((10.0, 10.0, 5.0), None)
    run(v, 20, t)
    flown = math.dist(start, v.pos)
    assert flown == pytest.approx(20.0, abs=0.1)
    expected = e.hover(20.0) + e.per_metre * flown
    assert start_level - v.level == pytest.approx(expected, rel=0.02)


def test_payload_drains_more(world):
    a, ta = flying(world)
    b, tb = flying(world)
    b.set_param("SIM_PAYLOAD_KG", 1.5)
    la, lb = a.level, b.level
    run(a, 10, ta)
    run(b, 10, tb)
    assert (lb - b.level) - (la - a.level) == pytest.approx(EnergyModel().per_kg_s * 1.5 * 10, rel=0.02)


def test_charges_only_landed_disarmed_on_a_pad(world):
    on_pad = SimVehicle("a", 1, world.charging_pads["charging_station_1"], world)
    off_pad = SimVehicle("b", 2, world.parking_stations["station_1"], world)
    for v in (on_pad, off_pad):
        v.set_param("SIM_BAT_LEVEL", 0.5)
        run(v, 10)
    assert on_pad.level == pytest.approx(0.5 + 10 * EnergyModel().charge_per_s, abs=1e-4)
    assert on_pad.charging
    assert off_pad.level == pytest.approx(0.5)
    on_pad.arm(100.0)
    level = on_pad.level
    run(on_pad, 5, 100.0)
    assert on_pad.level == pytest.approx(level)  # armed: no charging


def test_faker_modes(world):
    off_pad = SimVehicle("b", 2, world.parking_stations["station_1"], world)
    off_pad.set_param("SIM_BAT_LEVEL", 0.5)
    off_pad.set_param("SIM_BAT_MODE", BAT_ANY_LANDED)
    run(off_pad, 5)
    assert off_pad.level > 0.54  # recharges anywhere landed
    v = SimVehicle("a", 1, world.charging_pads["charging_station_1"], world)
    v.set_param("SIM_BAT_LEVEL", 0.5)
    v.set_param("SIM_BAT_MODE", BAT_NEVER)
    run(v, 5)
    assert v.level == pytest.approx(0.5)
    f, t = flying(world)
    f.set_param("SIM_BAT_MODE", BAT_STATIC)
    level = f.level
    run(f, 10, t)
    assert f.level == level  # static: the thesis's frozen battery
    f.set_param("SIM_BAT_MODE", 1)
    f.set_param("SIM_BAT_SCALE", 10.0)
    run(f, 10, t + 10)
    assert level - f.level == pytest.approx(10 * 10 * EnergyModel().hover_per_s, rel=0.02)


def test_critical_battery_lands_where_it_is_then_dead_at_zero(world):
    v, t = flying(world, 8.0)
    v.reposition((0.0, 0.0, 8.0), None)
    t = run(v, 10, t)
    xy = (v.pos[0], v.pos[1])
    v.set_param("SIM_BAT_LEVEL", 0.071)
    t = run(v, 2, t)
    assert v.mode is Mode.LAND and v.landed_state == LANDING
    assert any(e["event"] == "battery_critical" for e in v.events)
    assert v.arm(t) == 0  # already armed: fine
    t = run(v, 20, t)
    assert v.landed_state == ON_GROUND and math.hypot(v.pos[0] - xy[0], v.pos[1] - xy[1]) < 0.3
    t = run(v, 3, t)
    assert not v.armed and v.arm(t) == 2  # critically low: arming refused

    w, t = flying(world, 8.0)
    w.set_param("SIM_BAT_SCALE", 100.0)
    w.set_param("SIM_BAT_LEVEL", 0.02)  # below critical: lands, but dies on the way
    t = run(w, 10, t)
    assert w.dead and not w.armed and w.level == 0.0
    assert w.landed_state == ON_GROUND
    kinds = [e["event"] for e in w.events]
    assert "battery_dead" in kinds and kinds.index("battery_dead") < kinds.index("landed", kinds.index("battery_dead"))
    assert w.system_status() == 6  # MAV_STATE_EMERGENCY
    assert w.arm(t) == 2 and w.takeoff(5) == 2
    w.set_param("SIM_BAT_LEVEL", 1.0)  # a new battery revives it
    assert not w.dead and w.arm(t) == 0


def test_landed_by_the_critical_failsafe_it_arms_again_only_above_the_hysteresis(world):
    """PX4 keeps the critical warning (and refuses to arm) until the level is back 1 % above
    the threshold: a vehicle charging on its pad after the failsafe landing cannot take off
    at the threshold and fly on with the failsafe already spent (seen in `stress`)."""
    v, t = flying(world, 3.0)  # over charging_station_1: it lands on the pad and charges
    v.set_param("SIM_BAT_LEVEL", 0.0705)
    t = run(v, 2, t)
    assert v.mode is Mode.LAND
    while v.armed:  # lands, then PX4's auto-disarm
        t = run(v, 0.1, t)
    assert v.landed_state == ON_GROUND and v.level < v.params["BAT_CRIT_THR"]
    while v.level < v.params["BAT_CRIT_THR"] + 0.005:
        t = run(v, 0.1, t)
    assert v.level < v.params["BAT_CRIT_THR"] + 0.01 and v.arm(t) == 2  # still critical
    while v.level < v.params["BAT_CRIT_THR"] + 0.011:
        t = run(v, 0.1, t)
    assert v.arm(t) == 0


# ---------------------------------------------------------------- params


def test_params_refuse_nan_unknown_and_out_of_range():
    p = Params()
    for bad in (float("nan"), float("inf"), 1e9):
        with pytest.raises(ParamError):
            p.set("SIM_BAT_LEVEL", bad)
    with pytest.raises(ParamError):
        p.set("NO_SUCH", 1.0)
    assert p.set("SIM_BAT_MODE", 2.4) == 2.0  # integer-valued
    assert p.set("MIS_TAKEOFF_ALT", 3.3) == pytest.approx(3.3)  # stored as REAL32
    assert all(len(n) <= 16 for n in p.names())


# ---------------------------------------------------------------- streams


def test_message_intervals():
    s = Streams()
    assert set(s.due(0.0)) >= {0, 1, 33}
    assert 0 not in s.due(0.5) and 0 in s.due(1.0)
    assert s.set_interval(33, 100_000, 1.0) and s.get_interval_us(33) == 100_000
    assert s.set_interval(33, -1, 1.0) and 33 not in s.due(5.0) and s.get_interval_us(33) == -1
    assert s.set_interval(33, 0, 5.0) and s.get_interval_us(33) == 200_000
    assert not s.set_interval(9999, 1000, 5.0)


def test_fleet_extension_with_synthetic_vehicles(world):
    from acw.config import load_fleet, with_port_offset
    from sitl_stub.server import fleet_vehicles

    fleet = with_port_offset(load_fleet(world=world), 2000)
    vs = fleet_vehicles(world, fleet, 12)
    assert [v.id for v in vs[:5]] == fleet.ids() and len(vs) == 12
    assert [v.sysid for v in vs] == list(range(1, 13))
    assert len({v.api_port for v in vs}) == 12 and fleet.gcs_port not in {v.api_port for v in vs}
    assert vs[11].api_port == 24540 + 11 + 2000 and vs[11].stub_gcs_port == 18570 + 11 + 2000
    assert len({v.start for v in vs}) == 12  # nobody starts on top of another
    assert [v.id for v in fleet_vehicles(world, fleet, 2)] == ["uav_1", "uav_2"]
    with pytest.raises(ValueError, match="249"):
        fleet_vehicles(world, fleet, 250)  # MAVLink sysids are one byte; acw uses 250..255


class _NullLink:
    name = "gcs"

    def __init__(self) -> None:
        self.sent = []

    def send(self, msg, reply_to=None, bypass=False) -> None:
        self.sent.append(msg)


_FLOATS = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=32),
                    st.sampled_from([0.0, 1.0, -1.0, 21196.0, 3.0, 4.0, 6.0]))


@settings(max_examples=300, deadline=None)
@given(st.lists(st.tuples(st.sampled_from(sorted(HANDLERS) + [0, 1, 65535]),
                          st.lists(_FLOATS, min_size=7, max_size=7), st.sampled_from([None, 0, 3, 5, 6, 1, 11])),
                min_size=1, max_size=12))
def test_any_command_sequence_gives_a_result_and_a_sane_vehicle(world, cmds):
    """Hostile COMMAND_LONG/INT sequences: every one gets a MAV_RESULT, nothing raises, and the
    vehicle's state stays finite and inside the sim box (the fuzz test does the same over UDP)."""
    from sitl_stub.autopilot import Autopilot
    from sitl_stub.commands import Command, execute

    t = [0.0]
    v = SimVehicle("uav_1", 1, (0.0, 0.0, 0.0), world)
    ap = Autopilot(v, world, lambda: t[0], 0)
    link = _NullLink()
    for cmd, params, frame in cmds:
        r = execute(ap, Command(cmd, params, frame, frame is not None), link, ("127.0.0.1", 1))
        assert r in (0, 1, 2, 3, 4, RESULT_UNSUPPORTED_MAV_FRAME)
        for _ in range(25):
            t[0] += DT
            v.step(DT, t[0])
        assert all(math.isfinite(c) and abs(c) <= 10_000 for c in v.pos + v.vel)
        assert 0.0 <= v.level <= 1.0
