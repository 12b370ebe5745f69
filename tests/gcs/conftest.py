"""GCS test fixtures: a planner config whose beacon time-out (8 sim s = 0.8 wall s at the
tests' 10x) tolerates a loaded CI machine, and still keeps time-out steps short."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml


@pytest.fixture
def gcs_planner(tmp_path: Path) -> Path:
    p = tmp_path / "planner.yaml"
    p.write_text(yaml.safe_dump({"timing": {"beacon_period": 1.0, "beacon_timeout": 8.0}}))
    return p
