"""acw.journal: the one JSON-lines writer (`t` sim, `wall` wall, then the caller's fields)."""

from __future__ import annotations

import json
from pathlib import Path

from acw.journal import JournalFile


def test_records_are_stamped_written_and_flushed(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "j.jsonl"  # parent directories are created
    j = JournalFile(path, wall_clock=lambda: 1700000000.1234567)
    rec = j.append(12.34567, {"event": "start", "agent": "uav_1", "tools": {"x"}})
    assert rec == {"t": 12.346, "wall": 1700000000.123457, "event": "start", "agent": "uav_1", "tools": {"x"}}
    lines = path.read_text().splitlines()  # flushed: readable before close
    assert [json.loads(line) for line in lines] == [{**rec, "tools": ["x"]}]
    assert list(json.loads(lines[0])) == ["t", "wall", "event", "agent", "tools"]
    j.close()
    j.append(13.0, {"event": "late"})  # after close: stamped, not written, no error
    assert len(path.read_text().splitlines()) == 1


def test_appends_to_an_existing_file(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    for n in range(2):
        j = JournalFile(path, wall_clock=lambda: 0.0)
        j.append(float(n), {"event": "e", "n": n})
        j.close()
    assert [json.loads(line)["n"] for line in path.read_text().splitlines()] == [0, 1]


def test_no_file() -> None:
    j = JournalFile(None, wall_clock=lambda: 5.0)
    assert j.append(1.0, {"event": "e"}) == {"t": 1.0, "wall": 5.0, "event": "e"}
    j.close()


def test_every_process_writes_the_same_stamps(tmp_path: Path) -> None:
    """GCS, companion and stub journals all start with `t` (sim) and `wall`."""
    import io

    from gcs.journal import Journal as GcsJournal
    from onboard.log import AgentLog
    from sitl_stub.journal import Journal as StubJournal

    gcs = GcsJournal(tmp_path / "gcs.jsonl", None, lambda: 7.5)
    gcs.event("listening", port=1)
    gcs.close()
    agent = AgentLog("uav_1", lambda: 8.5, journal=tmp_path / "uav_1.jsonl", stream=io.StringIO())
    agent.event("ready")
    agent.close()
    stub = StubJournal(tmp_path / "stub.jsonl")
    stub.write(9.5, {"event": "start"})
    stub.close()
    for name, t, extra in (("gcs", 7.5, {}), ("uav_1", 8.5, {"agent": "uav_1"}), ("stub", 9.5, {"proc": "sitl"})):
        rec = json.loads((tmp_path / f"{name}.jsonl").read_text().splitlines()[0])
        assert list(rec)[:2] == ["t", "wall"] and rec["t"] == t and isinstance(rec["wall"], float)
        assert {k: rec[k] for k in extra} == extra
