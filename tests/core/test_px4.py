"""PX4's custom_mode, shared by the stub (encoding) and the GCS (naming)."""

from __future__ import annotations

from acw import px4
from sitl_stub.px4 import Mode


def test_every_mode_the_stub_flies_has_the_gcs_name():
    names = {m: px4.mode_name(m.custom_mode) for m in Mode}
    assert names == {Mode.HOLD: "Hold", Mode.TAKEOFF: "Takeoff", Mode.LAND: "Land", Mode.RTL: "RTL",
                     Mode.OFFBOARD: "Offboard"}


def test_px4_numbers_and_unknown_modes():
    assert px4.encode(px4.MAIN_AUTO, px4.SUB_MISSION) == 0x04040000
    assert px4.mode_name(0x04040000) == "Mission"
    assert px4.decode(px4.encode(7, 0)) == (7, 0) and px4.mode_name(px4.encode(7)) == "Stabilized"
    assert px4.mode_name(px4.encode(px4.MAIN_AUTO, 42)) == "PX4 4.42"
    assert px4.mode_name(0) == "PX4 0.0"
