"""`acw agent` as a command: refusals and exit codes."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def agent(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "onboard", *args], cwd=REPO, capture_output=True, text=True,
                          timeout=timeout)


def test_unknown_vehicle_is_refused() -> None:
    r = agent("--id", "uav_99", "--insecure")
    assert r.returncode == 2 and "no vehicle 'uav_99'" in r.stderr


def test_bad_tree_names_file_and_line(tmp_path: Path) -> None:
    bad = tmp_path / "bad.xml"
    bad.write_text('<root BTCPP_format="4" main_tree_to_execute="M">\n<BehaviorTree ID="M">\n<Flyaway/>\n'
                   "</BehaviorTree>\n</root>\n")
    r = agent("--id", "uav_1", "--insecure", "--tree", str(bad))
    assert r.returncode == 2 and f"{bad}:3:" in r.stderr and "Flyaway" in r.stderr


def test_no_autopilot_exits_1(port_offset: int, tmp_path: Path) -> None:
    journal = tmp_path / "j.jsonl"
    r = agent("--id", "uav_1", "--insecure", "--port-offset", str(port_offset), "--connect-timeout", "1",
              "--journal", str(journal))
    assert r.returncode == 1 and "no autopilot" in r.stdout
    assert '"event": "autopilot_error"' in journal.read_text()
