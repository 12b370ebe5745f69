"""The runner's parts on their own: supervisor, relay, telemetry listener, report writer."""

from __future__ import annotations

import asyncio
import json
import sys
from pathlib import Path
from typing import Any

import pytest
from pymavlink.dialects.v20 import common as mavlink2

from campaign.conditions import check
from campaign.netem import Relay
from campaign.observe import Observation
from campaign.ports import lease, run_ports
from campaign.processes import Supervisor
from campaign.report import RunResult, StepResult, write_report
from campaign.scenario import parse_scenario
from campaign.telemetry import Telemetry
from tests.campaign.statusdoc import status_document

PY = sys.executable


async def test_supervisor_exit_kill_restart(tmp_path: Path) -> None:
    sup = Supervisor(tmp_path)
    sup.add("ok", [PY, "-c", "print('hello'); import sys; sys.exit(0)"])
    sup.add("sleeper", [PY, "-c", "import time; print('up', flush=True); time.sleep(60)"])
    sup.add("crash", [PY, "-c", "import sys; sys.exit(3)"])
    await sup.start("ok")
    assert await sup.wait_exit("ok", 20) == 0
    assert "hello" in (tmp_path / "ok.log").read_text()
    await sup.start("sleeper")
    await asyncio.sleep(0.3)
    await sup.kill9("sleeper")
    m = sup.procs["sleeper"]
    assert not m.running and m.lives[-1].killed and m.returncode == -9
    await sup.restart("sleeper")
    assert sup.procs["sleeper"].running and len(m.lives) == 2
    await sup.start("crash")
    await sup.wait_exit("crash", 20)
    assert sup.procs["crash"].unexpected_exit() is not None  # a crash is never expected
    assert m.unexpected_exit() is None  # killed by us
    await sup.stop_all()
    assert not m.running and m.lives[-1].stopped
    log = (tmp_path / "sleeper.log").read_text()
    assert log.count("start sleeper") == 2  # one log across restarts


async def test_supervisor_kills_the_whole_group(tmp_path: Path) -> None:
    """kill -9 of a companion also kills what it spawned."""
    pidfile = tmp_path / "child.pid"
    code = (f"import subprocess, sys, time; p = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)']);"
            f"open({str(pidfile)!r}, 'w').write(str(p.pid)); time.sleep(60)")
    sup = Supervisor(tmp_path)
    sup.add("parent", [PY, "-c", code])
    await sup.start("parent")
    for _ in range(100):
        if pidfile.exists() and pidfile.read_text():
            break
        await asyncio.sleep(0.05)
    child = int(pidfile.read_text())
    await sup.kill9("parent")
    await asyncio.sleep(0.3)
    import os

    with pytest.raises(ProcessLookupError):
        for _ in range(20):
            os.kill(child, 0)  # still there (a zombie is reaped by init shortly)
            await asyncio.sleep(0.1)
            with open(f"/proc/{child}/stat") as f:
                if f.read().split()[2] == "Z":
                    raise ProcessLookupError


async def test_supervisor_must_exit_zero(tmp_path: Path) -> None:
    sup = Supervisor(tmp_path)
    m = sup.add("agent", [PY, "-c", "pass"])
    m.must_exit_zero = True
    await sup.start("agent")
    assert await sup.wait_exit("agent", 20) == 0
    assert m.unexpected_exit() is None


async def test_relay_loss_cut_and_gate() -> None:
    loop = asyncio.get_running_loop()
    got: list[bytes] = []

    class Echo(asyncio.DatagramProtocol):
        def connection_made(self, t):  # type: ignore[override]
            self.t = t

        def datagram_received(self, data, addr):  # type: ignore[override]
            got.append(data)
            self.t.sendto(b"re:" + data, addr)

    gcs, _ = await loop.create_datagram_endpoint(Echo, local_addr=("127.0.0.1", 0))
    relay = Relay(gcs.get_extra_info("sockname"), seed=1)
    port = await relay.add("uav_1")
    back: list[bytes] = []

    class Client(asyncio.DatagramProtocol):
        def datagram_received(self, data, addr):  # type: ignore[override]
            back.append(data)

    client, _ = await loop.create_datagram_endpoint(Client, local_addr=("127.0.0.1", 0))
    dest = ("127.0.0.1", port)
    client.sendto(b"x", dest)
    await asyncio.sleep(0.1)
    assert got == [] and relay.flows["uav_1"].spoke.is_set()  # gated
    relay.open_gate()
    client.sendto(b"a", dest)
    await asyncio.sleep(0.1)
    assert got == [b"a"] and back == [b"re:a"]
    relay.set_cut(["uav_1"], True)
    client.sendto(b"b", dest)
    await asyncio.sleep(0.1)
    assert got == [b"a"]
    relay.set_cut(["uav_1"], False)
    relay.set_loss(["uav_1"], 30)
    for i in range(400):
        client.sendto(b"%d" % i, dest)
        if i % 10 == 0:
            await asyncio.sleep(0.005)  # paced: a burst would overflow the socket buffers
    await asyncio.sleep(0.5)
    # Each datagram crosses twice (there and back) at 30 %: about 0.7 and 0.49 get through.
    assert 220 < len(got) - 1 < 340
    assert 130 < len(back) - 1 < 260
    relay.close()
    client.close()
    gcs.close()


def test_telemetry_decodes_position_battery_and_state() -> None:
    from acw.config import load_world

    world = load_world()
    t = [0.0]
    tel = Telemetry(world.origin, {1: "uav_1"}, lambda: t[0])
    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    lat, lon, alt = world.origin.to_geodetic((10.0, 20.0, 3.0))
    frames = [
        mav.global_position_int_encode(0, int(lat * 1e7), int(lon * 1e7), int(alt * 1000), 3000, 0, 0, 0, 0),
        mav.battery_status_encode(0, 0, 0, 2000, [3800] * 10, -1, -1, -1, 42),
        mav.extended_sys_state_encode(0, 2),
        mav.heartbeat_encode(2, 12, 129, 0, 4),
    ]
    data = b"".join(f.pack(mav) for f in frames)
    tel.feed(data)
    s = tel.states["uav_1"]
    assert s.position is not None and abs(s.position[0] - 10) < 0.01 and abs(s.position[1] - 20) < 0.01
    assert s.battery == 0.42 and s.armed and not s.on_ground
    tel.feed(b"\xfd garbage")  # never raises
    other = mavlink2.MAVLink(None, srcSystem=1, srcComponent=191)  # a companion, not the autopilot
    tel.feed(other.battery_status_encode(0, 0, 0, 2000, [3800] * 10, -1, -1, -1, 1).pack(other))
    assert s.battery == 0.42


async def test_stub_control_sets_through_the_shared_client() -> None:
    """The runner's StubControl: signed PARAM_SET from the telemetry socket, confirmed by the
    PARAM_VALUE echo the telemetry listener hands back; a stray echo of an older value is not
    the answer, and no answer means "not confirmed"."""
    from acw.config import load_fleet
    from acw.link.signing import Verdict, Verifier
    from campaign.control import BATTERY_MODE, StubControl

    fleet = load_fleet()
    v = fleet.vehicles[0]
    key = bytes(range(32))
    verifier = Verifier(key)
    parser = mavlink2.MAVLink(None)
    sent: list[tuple[str, float, tuple[str, int]]] = []
    answer = {"stray_first": True, "mute": False}

    class Transport:
        def sendto(self, data: bytes, addr: tuple[str, int]) -> None:
            msg = parser.parse_buffer(data)[0]
            assert verifier.check_msg(msg) is Verdict.OK and msg.get_srcComponent() == 190
            name = msg.param_id
            sent.append((name, msg.param_value, addr))
            if answer["mute"]:
                return
            loop = asyncio.get_running_loop()
            if answer["stray_first"]:  # someone else's read of the old value comes first
                answer["stray_first"] = False
                loop.call_soon(ctl.on_param_value, msg.target_system, name, -1.0)
            loop.call_soon(ctl.on_param_value, msg.target_system, name, msg.param_value)

    ctl = StubControl(fleet, Transport, key)
    assert await ctl.set_many([v.id], "SIM_BAT_MODE", BATTERY_MODE["anywhere"]) == []
    assert sent[-1] == ("SIM_BAT_MODE", 2.0, ("127.0.0.1", v.stub_gcs_port))
    answer["mute"] = True
    assert await ctl.set(v.id, "SIM_BAT_LEVEL", 0.5, attempts=2) is False
    assert sum(1 for s in sent if s[0] == "SIM_BAT_LEVEL") == 2  # resent once, then gave up


def _scenario():
    return parse_scenario("""\
vehicles: [uav_1, uav_2]
timeline:
  - add_task: {id: task_1, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2]]}
  - expect: {queue: {uav_1: [task_1], uav_2: ["recharge*"]}}
  - expect: {vehicle: uav_1, landed_on: pad}
""", "t.yaml")


def test_observation_checks_and_invariants(tmp_path: Path) -> None:
    from acw.config import load_world

    sc = _scenario()
    t = [0.0]
    tel = Telemetry(load_world().origin, {1: "uav_1", 2: "uav_2"}, lambda: t[0])
    obs = Observation(sc, tel)
    obs.on_status(1.0, thesis_status([{"id": "uav_1", "connected": True, "queue": ["task_1"]},
                                {"id": "uav_2", "connected": True, "queue": ["recharge_1"]}],
                               [{"id": "task_1", "type": "inspect", "state": "running", "agents": ["uav_1"]}]))
    assert check(sc.steps[1].expect[0], obs)[0]
    obs.on_agent_line(1.0, "uav_1", "[ INFO] [/uav_1/agent]: [GoNearWP] Moving near WP...")
    assert obs.agents["uav_1"].branch == "Inspect"
    obs.on_agent_line(1.1, "uav_1", "[ INFO] [/uav_1/agent]: [GoNearWP] halt requested")
    assert obs.agents["uav_1"].branch == "Inspect"  # halts do not change the branch
    obs.on_agent_event(2.0, "uav_1", {"event": "task_started", "task": "task_1", "type": "inspect"})
    assert obs.executing("uav_1") == "task_1"
    # Two airborne vehicles 0.2 m apart away from any pad: one violation, reported once.
    tel.states["uav_1"].position, tel.states["uav_2"].position = (30.0, 30.0, 3.0), (30.2, 30.0, 3.0)
    tel.states["uav_1"].landed_state = tel.states["uav_2"].landed_state = 2
    obs.check_vehicles(3.0)
    obs.check_vehicles(3.1)
    assert [v.invariant for v in obs.violations] == ["min_separation"]
    # A status asked for before a task was acknowledged may arrive after it without it.
    obs.acked["task_2"] = 5.0
    obs.on_status(9.0, thesis_status([], [{"id": "task_1", "type": "inspect", "state": "running"}]), asked=4.0)
    assert not any(v.invariant == "no_task_lost" for v in obs.violations)
    # Asked during start-up (before the timeline's zero, so a larger number than now).
    obs.on_status(6.0, thesis_status([], [{"id": "task_1", "type": "inspect", "state": "running"}]), asked=12.0)
    assert not any(v.invariant == "no_task_lost" for v in obs.violations)
    # An acknowledged task the GCS stops listing is lost.
    obs.acked["task_1"] = 1.0
    obs.on_status(9.0, thesis_status([], []))
    assert any(v.invariant == "no_task_lost" for v in obs.violations)
    obs.close(10.0)
    r = RunResult("t", "t.yaml", "", "thesis", 10, 0, 0, "now", verdict="fail",
                  steps=[StepResult(0, 3, "add", "action", 0.0, 1.0, "pass")])
    files = write_report(tmp_path, r, sc, obs)
    names = {f.name for f in files}
    assert {"report.json", "report.md", "trajectories.png", "battery.png", "gantt.png"} <= names
    data = json.loads((tmp_path / "report.json").read_text())
    assert data["violations"] == [] or data["steps"][0]["verdict"] == "pass"
    assert data["gantt"][0]["task"] == "task_1"
    assert "| 1 | 3 |" in (tmp_path / "report.md").read_text()


def test_port_lease_is_exclusive() -> None:
    a = lease(5)
    try:
        b = lease(5, rng=__import__("random").Random(a.offset))
        try:
            assert a.offset != b.offset
        finally:
            b.release()
        with pytest.raises(RuntimeError):
            lease(5, preferred=a.offset)
    finally:
        a.release()
    assert len(run_ports(0, 2)) == 7


def test_observation_reads_status_through_the_shared_schema() -> None:
    """A status document acw.status refuses changes nothing the verdicts are based on."""
    from acw.config import load_world
    from acw.status import StatusError

    sc = _scenario()
    obs = Observation(sc, Telemetry(load_world().origin, {1: "uav_1", 2: "uav_2"}, lambda: 0.0))
    obs.on_status(1.0, thesis_status([{"id": "uav_1", "connected": True, "queue": ["task_1"]}], []))
    assert obs.gcs_up and obs.agents["uav_1"].queue == ["task_1"]
    obs.on_gcs_down()
    bad = thesis_status([{"id": "uav_1", "connected": "yes"}], [])
    with pytest.raises(StatusError, match=r"agents\[0\]\.connected"):
        obs.on_status(2.0, bad)
    assert not obs.gcs_up and obs.agents["uav_1"].connected


def test_vocabulary_registries_match_the_docs() -> None:
    """Every action and condition key of the registries is documented in docs/scenarios.md,
    and each entry says what it does."""
    from acw import paths
    from campaign.actions import ACTIONS
    from campaign.conditions import KINDS, SUBJECTS

    text = (paths.ROOT / "docs" / "scenarios.md").read_text()
    actions = text.split("### Actions", 1)[1].split("###", 1)[0]
    conditions = text.split("### Conditions", 1)[1].split("###", 1)[0]
    for name, a in ACTIONS.items():
        assert f"`{name}`" in actions, name
        assert a.doc and "\n" not in a.doc
    for key in SUBJECTS:
        assert f"{{{key}: " in conditions, key
    for k in KINDS.values():
        assert k.key in conditions, k.name
        assert k.doc and "\n" not in k.doc


def thesis_status(agents: list[dict[str, Any]], tasks: list[dict[str, Any]]) -> dict[str, Any]:
    return status_document(agents, tasks, policy="thesis")
