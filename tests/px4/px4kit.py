"""A real PX4 SITL (SIH quadrotor, headless) for the optional `px4` suite, and the acw
processes that fly it: `acw gcs` and `acw agent` as real processes, driven by the operator
CLI exactly as an operator would.

The PX4 binary is never part of acw: the suite runs the one named by ACW_PX4_BIN (the
`bin/px4` of PX4's default SITL build, with its `etc/` beside `bin/`) and skips without it.

PX4 instance i binds its GCS link on 18570+i (sending to 14550) and its API link on 14580+i
(sending to 14540+i): PX4's own fixed ports, so the run uses acw's port offset 0, leased through
campaign.ports like every other run so that no parallel run takes those ports meanwhile.
"""

from __future__ import annotations

import asyncio
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from acw.journal import read_records

ROOT = Path(__file__).resolve().parents[2]
PY = sys.executable
ENV_BIN = "ACW_PX4_BIN"

# Wall seconds. PX4 SIH publishes a home position a few seconds after boot and passes its
# pre-arm checks a few seconds later; a loaded machine gets generous bounds.
BOOT_TIMEOUT = 90.0
STOP_TIMEOUT = 15.0


def px4_binary() -> Path | None:
    """The PX4 SITL binary named by ACW_PX4_BIN, or None when unset or not an executable file."""
    value = os.environ.get(ENV_BIN, "")
    if not value:
        return None
    p = Path(value)
    return p if p.is_file() and os.access(p, os.X_OK) else None


@dataclass(frozen=True)
class Home:
    """PX4's HOME_POSITION: geodetic degrees and metres AMSL."""

    lat: float
    lon: float
    alt: float


class Px4Sitl:
    """One PX4 SITL instance with the SIH quadrotor, headless (`-d`: no shell), in its own
    fresh working directory (PX4 keeps its parameters there)."""

    def __init__(self, binary: Path, run_dir: Path, instance: int = 0, params: dict[str, str] | None = None) -> None:
        self.binary, self.instance = binary, instance
        self.dir = run_dir / f"px4-{instance}"
        self.etc = binary.parent.parent / "etc"  # the ROMFS beside bin/ of the build
        self.params = params or {}
        self.proc: subprocess.Popen[bytes] | None = None
        self.out_path = self.dir / "px4.out"

    @property
    def api_port(self) -> int:  # where PX4 sends its API/offboard link (the companion's udpin)
        return 14540 + self.instance

    def start(self) -> Px4Sitl:
        self.dir.mkdir(parents=True, exist_ok=False)
        env = dict(os.environ, PX4_SYS_AUTOSTART="10040", PX4_SIM_MODEL="sihsim_quadx")
        env.update({f"PX4_PARAM_{k}": v for k, v in self.params.items()})
        self._out = open(self.out_path, "wb")
        # Its own session: the finalizer signals this process and nothing else.
        self.proc = subprocess.Popen([str(self.binary), "-i", str(self.instance), "-d", str(self.etc)],
                                     cwd=self.dir, env=env, stdin=subprocess.DEVNULL, stdout=self._out,
                                     stderr=subprocess.STDOUT, start_new_session=True)
        return self

    def wait_ready(self, timeout: float = BOOT_TIMEOUT) -> Home:
        """Listen where PX4 sends its API link until it reports a home position and passes its
        pre-arm checks (SYS_STATUS's pre-arm bit healthy: PX4 refuses to arm before that, for
        about 10 s after boot). Returns the home. The socket is closed before returning, so the
        companion can bind the port."""
        from pymavlink import mavutil

        m = mavutil.mavlink_connection(f"udpin:127.0.0.1:{self.api_port}", source_system=245, source_component=190)
        home: Home | None = None
        armable = False
        deadline = time.monotonic() + timeout
        try:
            while not (home and armable):
                if self.proc is None or self.proc.poll() is not None:
                    raise AssertionError(f"PX4 exited ({self.proc and self.proc.returncode}) while booting:\n"
                                         f"{self.output()[-3000:]}")
                if time.monotonic() > deadline:
                    raise AssertionError(f"PX4 not ready within {timeout} s (home {home}, pre-arm ok {armable}):\n"
                                         f"{self.output()[-3000:]}")
                msg = m.recv_match(type=["HOME_POSITION", "SYS_STATUS"], blocking=True, timeout=1.0)
                if msg is None:
                    continue
                if msg.get_type() == "HOME_POSITION":
                    home = Home(msg.latitude / 1e7, msg.longitude / 1e7, msg.altitude / 1000.0)
                else:
                    bit = mavutil.mavlink.MAV_SYS_STATUS_PREARM_CHECK
                    armable = bool(msg.onboard_control_sensors_health & bit)
        finally:
            m.close()
        return home

    def output(self) -> str:
        return self.out_path.read_text(errors="replace") if self.out_path.exists() else ""

    def stop(self) -> None:
        """SIGTERM (PX4 shuts down cleanly), then SIGKILL if it does not end in time."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(STOP_TIMEOUT)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if getattr(self, "_out", None):
            self._out.close()


# ------------------------------------------------------------------ the scene around PX4


def world_around(home: Home) -> dict[str, Any]:
    """A small world whose origin is PX4's home, so the vehicle spawns on charging_station_1
    (0, 0, 0). Everything lies within ~10 m: PX4 flies in real time."""
    return {
        "origin": {"lat": home.lat, "lon": home.lon, "alt": home.alt},
        "bounds": {"min": [-40.0, -40.0, 0.0], "max": [40.0, 40.0, 30.0]},
        "charging_pads": {"charging_station_1": [0.0, 0.0, 0.0], "charging_station_2": [6.0, 0.0, 0.0]},
        "parking_stations": {"station_1": [-4.0, 4.0, 0.0]},
        "tool_stations": {"tool_station_1": [3.0, 6.0, 0.9]},
        "tools": {"hammer": {"mass": 1.5, "station": "tool_station_1"}},
        "humans": {"human_target_1": [6.0, 9.0, 1.85]},
    }


def fleet_file() -> dict[str, Any]:
    """uav_1 is PX4 instance 0 (sysid 1), on PX4's own ports (offset 0)."""
    return {"gcs": {"host": "127.0.0.1", "port": 14550}, "port_offset": 0,
            "vehicles": [{"id": "uav_1", "type": "physical", "start": "charging_station_1"}]}


def planner_file(energy: dict[str, float] | None = None) -> dict[str, Any]:
    data = yaml.safe_load((ROOT / "config" / "planner.yaml").read_text())
    data["energy"].update(energy or {})
    return data


# ------------------------------------------------------------------ the companion process


class AgentProcess:
    """`acw agent` as a real process; its JSON-lines journal read back as it grows."""

    def __init__(self, tmp: Path, args: list[str]) -> None:
        self.journal, self.bt_log, self.out_path = tmp / "agent.jsonl", tmp / "bt.log", tmp / "agent.out"
        self.args = [PY, "-m", "acw_cli", "agent", *args, "--speedup", "1", "--journal", str(self.journal),
                     "--bt-log", str(self.bt_log), "--tlog", str(tmp / "agent.tlog"), "--connect-timeout", "60"]
        self.proc: subprocess.Popen[bytes] | None = None

    def start(self) -> AgentProcess:
        self._out = open(self.out_path, "wb")
        self.proc = subprocess.Popen(self.args, stdout=self._out, stderr=subprocess.STDOUT, cwd=ROOT)
        return self

    def events(self, name: str | None = None) -> list[dict[str, Any]]:
        return read_records(self.journal, name)

    def mark(self) -> int:
        return len(self.events())

    def lines(self, since: int = 0) -> list[str]:
        return [e["text"] for e in self.events()[since:] if e.get("event") == "console"]

    def tail(self, n: int = 40) -> str:
        return "\n".join(self.lines()[-n:])

    async def wait_event(self, name: str, pred: Callable[[dict[str, Any]], bool] | None = None, *,
                         timeout: float = 120.0, since: int = 0) -> dict[str, Any]:
        deadline = time.monotonic() + timeout
        while True:
            for rec in self.events()[since:]:
                if rec.get("event") == name and (pred is None or pred(rec)):
                    return rec
            if self.proc is not None and self.proc.poll() is not None:
                raise AssertionError(f"acw agent exited ({self.proc.returncode}) waiting for {name}:\n{self.tail()}")
            if time.monotonic() > deadline:
                raise AssertionError(f"no {name} event within {timeout} s:\n{self.tail()}")
            await asyncio.sleep(0.1)

    async def wait_line(self, text: str, *, timeout: float = 120.0, since: int = 0) -> dict[str, Any]:
        return await self.wait_event("console", lambda r: text in r["text"], timeout=timeout, since=since)

    async def wait_exit(self, timeout: float) -> int:
        assert self.proc is not None
        deadline = time.monotonic() + timeout
        while self.proc.poll() is None:
            if time.monotonic() > deadline:
                raise AssertionError(f"acw agent still running after {timeout} s:\n{self.tail()}")
            await asyncio.sleep(0.1)
        return self.proc.returncode

    def stop(self) -> int | None:
        """SIGTERM (the companion lands the vehicle and exits), SIGKILL if it does not."""
        if self.proc is not None and self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(60)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if getattr(self, "_out", None):
            self._out.close()
        return self.proc.returncode if self.proc else None
