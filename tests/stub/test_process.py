"""The stub as a real process (`python -m acw_cli sitl`), `acw sitl-ctl` against it, and
MAVProxy connected headless to the GCS port."""

from __future__ import annotations

import asyncio
import json
import os
import shutil
import signal
import sys
from pathlib import Path

import pytest
from stubkit import GcsSocket, running_stub

from sitl_stub.params import Params

pytestmark = pytest.mark.timeout(90)
ACW = [sys.executable, "-m", "acw_cli"]


async def _run(*args: str, timeout: float = 30.0) -> tuple[int, str, str]:
    p = await asyncio.create_subprocess_exec(*args, stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE)
    out, err = await asyncio.wait_for(p.communicate(), timeout)
    return p.returncode, out.decode(), err.decode()


async def _read_until(stream: asyncio.StreamReader, needle: str, timeout: float, seen: list[str]) -> None:
    async def scan() -> None:
        while True:
            line = await stream.readline()
            if not line:
                raise EOFError(f"stream ended before {needle!r}; got: {''.join(seen)[-2000:]}")
            seen.append(line.decode(errors="replace"))
            if needle in seen[-1]:
                return
    await asyncio.wait_for(scan(), timeout)


async def test_stub_process_with_sitl_ctl(fleet, key_file, tmp_path, port_offset):
    key = key_file.read_bytes()
    journal = tmp_path / "sitl.jsonl"
    gcs = await GcsSocket.open(fleet.gcs_port, key)
    proc = await asyncio.create_subprocess_exec(
        *ACW, "sitl", "--port-offset", str(port_offset), "--speedup", "10", "--vehicles", "3",
        "--key", str(key_file), "--journal", str(journal), "--status-every", "0.5",
        stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.PIPE,
    )
    out: list[str] = []
    try:
        await _read_until(proc.stdout, "acw sitl: 3 vehicle(s)", 30, out)
        sysids = set()
        await gcs.wait_for(lambda m: m.get_type() == "HEARTBEAT" and (sysids.add(m.get_srcSystem()) or sysids == {1, 2, 3}), 15)
        await _read_until(proc.stdout, "uav_3", 10, out)  # the readable state table

        code, text, err = await _run(*ACW, "sitl-ctl", "--port-offset", str(port_offset), "--key", str(key_file),
                                     "--vehicle", "uav_2", "SIM_BAT_LEVEL", "0.3")
        assert code == 0, err
        assert text.strip() == "uav_2 SIM_BAT_LEVEL = 0.3"
        await gcs.wait_for(lambda m: m.get_type() == "BATTERY_STATUS" and m.get_srcSystem() == 2
                           and m.battery_remaining in (30, 31), 10)
        code, text, err = await _run(*ACW, "sitl-ctl", "--port-offset", str(port_offset), "--key", str(key_file),
                                     "--vehicle", "uav_1", "--vehicle", "uav_3", "SIM_BAT_MODE")
        assert code == 0 and text.split("\n")[:2] == ["uav_1 SIM_BAT_MODE = 1", "uav_3 SIM_BAT_MODE = 1"], (text, err)
        # Without the key the stub does not answer (unsigned frames are dropped).
        code, text, err = await _run(*ACW, "sitl-ctl", "--port-offset", str(port_offset), "--insecure",
                                     "--timeout", "1", "--vehicle", "uav_1", "SIM_BAT_MODE")
        assert code == 1 and "no PARAM_VALUE" in err
    finally:
        gcs.close()
        if proc.returncode is None:
            proc.send_signal(signal.SIGTERM)
        rest, _ = await asyncio.wait_for(proc.communicate(), 15)
    assert proc.returncode == 0
    events = [json.loads(line) for line in journal.read_text().splitlines()]
    kinds = [e["event"] for e in events]
    assert kinds[0] == "start" and kinds[-1] == "stop"
    assert {"vehicle": "uav_2", "name": "SIM_BAT_LEVEL"}.items() <= next(e for e in events if e["event"] == "param").items()


async def test_refuses_to_start_without_a_key(tmp_path, port_offset):
    code, out, err = await _run(*ACW, "sitl", "--port-offset", str(port_offset), "--key", str(tmp_path / "none.key"))
    assert code == 2
    assert "acw keygen" in err and "--insecure" in err


@pytest.mark.skipif(shutil.which("mavproxy.py", path=str(Path(sys.executable).parent)) is None,
                    reason="MAVProxy not installed")
async def test_mavproxy_sees_the_vehicles(world, fleet, tmp_path):
    mavproxy = str(Path(sys.executable).parent / "mavproxy.py")
    async with running_stub(world, fleet, key=None, speedup=2.0):  # MAVProxy talks unsigned (--insecure)
        proc = await asyncio.create_subprocess_exec(
            mavproxy, f"--master=udpin:127.0.0.1:{fleet.gcs_port}", "--non-interactive", "--daemon",
            f"--state-basedir={tmp_path}", "--cmd=set heartbeat 1",
            stdout=asyncio.subprocess.PIPE, stderr=asyncio.subprocess.STDOUT, cwd=tmp_path,
            env={**os.environ, "HOME": str(tmp_path), "PYTHONUNBUFFERED": "1"},
        )
        out: list[str] = []
        want = {f"Detected vehicle {v.sysid}:1" for v in fleet.vehicles} | {f"Received {len(Params())} parameters"}

        async def scan() -> None:
            while want:
                line = (await proc.stdout.readline()).decode(errors="replace")
                if not line:
                    raise EOFError
                out.append(line)
                want.difference_update({w for w in want if w in line})
        try:
            try:
                await asyncio.wait_for(scan(), 40)
            except (TimeoutError, EOFError):
                raise AssertionError(f"MAVProxy never said {want}; it said: {''.join(out)}") from None
            text = "".join(out)
            assert "online system" in text and "LOITER" in text  # PX4's AUTO.LOITER, as MAVProxy names Hold
        finally:
            proc.terminate()
            await asyncio.wait_for(proc.communicate(), 15)
