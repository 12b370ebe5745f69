"""A port offset per run, so campaigns and test suites can run side by side on one machine.

Every UDP port of a run (GCS 14550, API 14540+i, stub 14580+i and 18570+i) is shifted
by the run's offset (acw.config.with_port_offset). An offset is taken
only if all of those ports bind right now, and is held with an exclusive lock file for
the run's lifetime, so two runners starting at the same moment never pick the same one.
"""

from __future__ import annotations

import fcntl
import os
import random
import socket
import tempfile
from pathlib import Path
from typing import IO

from acw.config import (
    GCS_PORT,
    HIGH_API_PORT_BASE,
    PX4_API_PORT_BASE,
    STUB_API_BIND_BASE,
    STUB_GCS_BIND_BASE,
)

LOCK_DIR = Path(tempfile.gettempdir()) / "acw-port-offsets"


def run_ports(offset: int, vehicles: int) -> list[int]:
    ports = [GCS_PORT + offset]
    for i in range(vehicles):
        api = PX4_API_PORT_BASE + i if i < 10 else HIGH_API_PORT_BASE + i
        ports += [api + offset, STUB_API_BIND_BASE + i + offset, STUB_GCS_BIND_BASE + i + offset]
    return ports


def ports_free(offset: int, vehicles: int) -> bool:
    socks = []
    try:
        for p in run_ports(offset, vehicles):
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            socks.append(s)
            s.bind(("127.0.0.1", p))
        return True
    except OSError:
        return False
    finally:
        for s in socks:
            s.close()


class PortLease:
    """An offset held for one run; release() (or process exit) frees it."""

    def __init__(self, offset: int, lock: IO[str] | None) -> None:
        self.offset = offset
        self._lock = lock

    def release(self) -> None:
        if self._lock is not None:
            try:
                fcntl.flock(self._lock, fcntl.LOCK_UN)
                self._lock.close()
            finally:
                self._lock = None


def lease(vehicles: int, preferred: int | None = None, rng: random.Random | None = None) -> PortLease:
    """A free offset: `preferred` if given and free, else a random multiple of 100 in 1000..14000.

    The stub's API ports (14580+i) and GCS-link ports (18570+i) of runs 4000 apart can meet
    for fleets above 10 vehicles, so the bind check covers the whole range of both runs.
    """
    LOCK_DIR.mkdir(parents=True, exist_ok=True)
    candidates = [preferred] if preferred is not None else [o for o in range(1000, 14001, 100)]
    if preferred is None:
        (rng or random.Random(os.getpid())).shuffle(candidates)
    for off in candidates:
        f = open(LOCK_DIR / f"offset-{off}.lock", "w")
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        if ports_free(off, vehicles):
            return PortLease(off, f)
        fcntl.flock(f, fcntl.LOCK_UN)
        f.close()
    raise RuntimeError(f"no free port range for a run of {vehicles} vehicles"
                       + (f" at offset {preferred}" if preferred is not None else ""))
