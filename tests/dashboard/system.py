"""A real run for the dashboard's tests: `acw sitl`, `acw gcs` and five `acw agent` processes
on a shifted port range, signed, as the campaigns start them."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

from acw.config import Fleet, fleet_to_dict
from acw.link.keys import generate_key

PY = [sys.executable, "-m", "acw_cli"]


class System:
    def __init__(self, root: Path, fleet: Fleet, speedup: float = 2.0) -> None:
        self.root, self.fleet, self.speedup = root, fleet, speedup
        self.fleet_file = root / "fleet.yaml"
        self.key_file = root / "signing.key"
        self.db = root / "gcs.db"
        self.procs: dict[str, subprocess.Popen] = {}
        root.mkdir(parents=True, exist_ok=True)
        self.fleet_file.write_text(yaml.safe_dump(fleet_to_dict(fleet)))
        generate_key(self.key_file)

    @property
    def gcs_port(self) -> int:
        return self.fleet.gcs_port

    def _start(self, name: str, argv: list[str]) -> None:
        log = open(self.root / f"{name}.log", "ab")
        self.procs[name] = subprocess.Popen(PY + argv, stdout=log, stderr=log, stdin=subprocess.DEVNULL,
                                            start_new_session=True, cwd=self.root)

    def common(self) -> list[str]:
        return ["--fleet", str(self.fleet_file), "--key", str(self.key_file), "--speedup", str(self.speedup)]

    def start_gcs(self) -> None:
        self._start("gcs", ["gcs", *self.common(), "--db", str(self.db), "--journal", str(self.root / "gcs.jsonl")])

    def start(self) -> System:
        self._start("stub", ["sitl", *self.common(), "--quiet"])
        self.start_gcs()
        for v in self.fleet.vehicles:
            self._start(v.id, ["agent", "--id", v.id, *self.common(), "--gcs", f"127.0.0.1:{self.gcs_port}"])
        return self

    def status(self) -> dict:
        out = subprocess.run(PY + ["status", "--json", "--gcs", f"127.0.0.1:{self.gcs_port}", "--key",
                                   str(self.key_file), "--timeout", "2"], capture_output=True, text=True)
        return json.loads(out.stdout) if out.returncode == 0 else {}

    def wait_connected(self, n: int = 5, timeout: float = 60.0) -> dict:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            st = self.status()
            if sum(a.get("connected", False) for a in st.get("agents", [])) >= n:
                return st
            time.sleep(0.5)
        raise TimeoutError(f"fewer than {n} agents connected; logs in {self.root}")

    def kill(self, name: str, sig: int = signal.SIGKILL) -> None:
        p = self.procs.get(name)
        if p and p.poll() is None:
            os.killpg(p.pid, sig)
            p.wait(10)

    def stop(self) -> None:
        for name in list(self.procs):
            p = self.procs[name]
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        deadline = time.monotonic() + 5
        for p in self.procs.values():
            try:
                p.wait(max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(5)
