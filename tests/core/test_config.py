"""Config files load into typed objects; broken files fail naming file, key and reason."""

from __future__ import annotations

import pytest

from acw.config import ConfigError, load_fleet, load_planner, load_world, parse_fleet, parse_world
from acw.tasks import AcwType


def test_bundled_world_matches_the_thesis(world):
    assert world.charging_pads["charging_station_2"] == (0.0, 20.0, 0.0)
    assert world.parking_stations["station_3"] == (5.0, 10.0, 0.0)
    assert world.tools["hammer"].mass == 1.5
    assert world.tool_position("hammer") == (-2.0, 5.0, 0.9)
    assert world.humans["human_target_1"] == (0.0, 10.0, 1.85)
    assert world.origin.lat == pytest.approx(38.138728)


def test_bundled_fleet(world):
    fleet = load_fleet(world=world)
    assert [v.type for v in fleet.vehicles] == [AcwType.PHYSICAL, AcwType.INSPECTION] + [AcwType.SAFETY] * 3
    assert fleet.vehicles[2].start == world.charging_pads["charging_station_3"]
    assert [v.api_port for v in fleet.vehicles] == [14540, 14541, 14542, 14543, 14544]
    assert fleet.vehicles[4].sysid == 5 and fleet.vehicles[4].stub_gcs_port == 18574


def test_planner_defaults_load():
    cfg = load_planner()
    assert cfg.weights.type == 20 and cfg.weights.interruption == 3
    assert cfg.timing.beacon_timeout == 5.0


def test_world_error_names_file_key_and_reason(tmp_path, world):
    bad = tmp_path / "world.yaml"
    bad.write_text((open("config/world.yaml").read()).replace("human_target_2: [-5.0, 15.0, 1.8]", "human_target_2: [a, 15.0]"))
    with pytest.raises(ConfigError) as e:
        load_world(bad)
    assert str(bad) in str(e.value) and "humans.human_target_2" in str(e.value) and "[x, y, z]" in str(e.value)


def test_broken_yaml_names_the_line(tmp_path):
    bad = tmp_path / "w.yaml"
    bad.write_text("origin: {lat: 1\nbounds: [\n")
    with pytest.raises(ConfigError, match=r"invalid YAML: line \d+"):
        load_world(bad)


def test_fleet_rejects_unknown_type_and_pad(world):
    with pytest.raises(ConfigError, match=r"vehicles\[0\]\.type: unknown ACW type 'tank'"):
        parse_fleet({"vehicles": [{"id": "a", "type": "tank", "start": "charging_station_1"}]}, world)
    with pytest.raises(ConfigError, match=r"vehicles\[0\]\.start: unknown pad"):
        parse_fleet({"vehicles": [{"id": "a", "type": "safety", "start": "nowhere"}]}, world)


def test_unknown_key_is_named(world):
    with pytest.raises(ConfigError, match=r"colour: unknown key"):
        parse_world({"origin": {"lat": 0, "lon": 0}, "bounds": {"min": [0, 0, 0], "max": [1, 1, 1]},
                     "charging_pads": {"p": [0, 0, 0]}, "parking_stations": {}, "colour": 1})


def test_planner_rejects_bad_policy(tmp_path):
    p = tmp_path / "planner.yaml"
    p.write_text("policy: magic\n")
    with pytest.raises(ConfigError, match="policy: unknown policy 'magic'"):
        load_planner(p)
