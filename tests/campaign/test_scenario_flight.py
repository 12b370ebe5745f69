"""A scenario's `flight:` header overrides the planner config's flight layers for that run.

Checked by the planner config's own parser on the merged data (refused with the scenario's
line and the key), and written to the run directory for every process by the runner.
"""

from __future__ import annotations

import textwrap
from dataclasses import replace
from pathlib import Path

import pytest
import yaml

from acw import paths
from acw.config import load_planner
from campaign.commands import RunFiles
from campaign.runner import write_planner
from campaign.scenario import ScenarioError, load_scenario, parse_scenario

TIMELINE = """\
timeline:
  - at: 0
    mission_over: true
"""


def scenario(header: str, file: str = "f.yaml"):
    return parse_scenario(textwrap.dedent(header) + TIMELINE, file)


def refuse(header: str) -> ScenarioError:
    with pytest.raises(ScenarioError) as e:
        scenario(header, "bad.yaml")
    return e.value


def test_override_applied_rest_unchanged() -> None:
    sc = scenario("""\
        synthetic_fleet: 20
        flight: {count: 20, base: 4.0}
    """)
    base = load_planner(paths.DEFAULT_PLANNER)
    f = sc.planner.flight
    assert f.count == 20 and f.base == 4.0
    assert (f.spacing, f.direct_within) == (base.flight.spacing, base.flight.direct_within)
    assert f.altitude(19) == pytest.approx(4.0 + 19 * base.flight.spacing)  # one layer per vehicle
    assert len({f.altitude(v.instance) for v in sc.fleet.vehicles}) == 20
    # Everything else is the planner config's; the energy model budgets the new layers.
    assert replace(sc.planner, flight=base.flight, energy=base.energy) == base
    assert replace(sc.planner.energy, transit_low=base.energy.transit_low,
                   transit_high=base.energy.transit_high) == base.energy
    assert (sc.planner.energy.transit_low, sc.planner.energy.transit_high) == (f.low, f.high)
    assert sc.flight_override == {"count": 20, "base": 4.0}


def test_no_override_keeps_the_file() -> None:
    sc = scenario("name: t\n")
    assert sc.flight_override is None and sc.planner_data is None
    assert sc.planner == load_planner(paths.DEFAULT_PLANNER)


@pytest.mark.parametrize("header, line, words", [
    ("flight: {count: twenty}\n", 1, ["flight.count", "expected an integer, got 'twenty'"]),
    ("name: t\nflight:\n  base: 4.0\n  count: 99\n", 4, ["flight.count", "must be between 0 and 64"]),
    ("name: t\nflight:\n  base: 4.0\n  cuont: 20\n", 4, ["flight.cuont", "unknown key", "count"]),
    ("flight: {base: -1}\n", 1, ["flight.base", "must be >= 0"]),
    ("flight: {spacing: 0.2}\n", 1, ["flight.spacing", "at least 0.5 m"]),
    ("flight: 20\n", 1, ["flight", "expected a mapping"]),
])
def test_bad_override_refused(header: str, line: int, words: list[str]) -> None:
    e = refuse(header)
    assert e.line == line and e.file == "bad.yaml"
    for w in words:
        assert w in e.reason


def test_override_conflicting_with_the_file(tmp_path: Path) -> None:
    """A key the scenario does not give is named with the planner file it comes from."""
    planner = tmp_path / "planner.yaml"
    planner.write_text("flight: {spacing: 0.3, count: 0}\n")
    e = refuse(f"""\
        planner_config: {planner}
        flight: {{count: 5}}
    """)
    assert e.line == 2 and "flight.spacing (from" in e.reason and str(planner) in e.reason


def test_write_planner_merges_into_the_file(tmp_path: Path) -> None:
    sc = scenario("""\
        synthetic_fleet: 20
        flight: {count: 20, base: 4.0}
    """)
    files = RunFiles(tmp_path / "run")
    files.make()
    written = write_planner(files, sc)
    assert written == files.planner == tmp_path / "run" / "planner.yaml"
    assert written.read_text().startswith("# Written by acw campaign for this run")
    loaded = load_planner(written)
    assert replace(loaded, source=sc.planner.source) == sc.planner
    assert loaded.flight == replace(load_planner(paths.DEFAULT_PLANNER).flight, count=20, base=4.0)
    # Every other section exactly as in the original file, in its order.
    original = yaml.safe_load(paths.DEFAULT_PLANNER.read_text())
    data = yaml.safe_load(written.read_text())
    assert list(data) == list(original)
    assert {k: v for k, v in data.items() if k != "flight"} == {k: v for k, v in original.items() if k != "flight"}
    assert data["flight"] == {**original["flight"], "count": 20, "base": 4.0}


def test_write_planner_without_override_passes_the_original(tmp_path: Path) -> None:
    sc = scenario("name: t\n")
    files = RunFiles(tmp_path)
    assert write_planner(files, sc) == sc.planner_path
    assert not files.planner.exists()


def test_stress_has_one_layer_per_vehicle() -> None:
    sc = load_scenario(paths.MISSIONS_DIR / "stress.yaml")
    assert sc.planner.flight.count >= len(sc.agents) == 20
    assert sc.planner.flight.base == 4.0


def test_shared_pads_in_the_header_is_merged_checked_and_written(tmp_path: Path) -> None:
    base = load_planner(paths.DEFAULT_PLANNER)
    sc = scenario("name: t\nshared_pads: true\nflight: {count: 20, base: 4.0}\n")
    assert sc.planner.shared_pads is True and sc.planner.flight.count == 20
    assert replace(sc.planner, shared_pads=base.shared_pads, flight=base.flight, energy=base.energy) == base
    files = RunFiles(tmp_path / "run")
    files.make()
    loaded = load_planner(write_planner(files, sc))
    assert loaded.shared_pads is True and loaded.flight.count == 20
    assert scenario("name: t\nshared_pads: false\n").planner.shared_pads is False
    e = refuse("name: t\nshared_pads: yes please\n")
    assert str(e).startswith("bad.yaml:2:") and "shared_pads: expected true or false, got 'yes please'" in str(e)
