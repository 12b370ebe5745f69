"""MAVLink telemetry logs (.tlog): what mavlogdump, MAVProxy and QGroundControl read.

A .tlog is just, for every frame, an 8-byte big-endian timestamp (µs since the Unix epoch)
followed by the raw frame. `TlogWriter` writes one; `read_tlog` reads one back with the acw
dialect; `use_acw_dialect_in_mavutil()` lets pymavlink's mavutil (and so mavlogdump run
in-process) decode the acw messages too; `python -m acw.link.dump FILE [mavlogdump options]`
runs pymavlink's mavlogdump that way.
"""

from __future__ import annotations

import os
import struct
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from acw.dialect import mavlink

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Appends frames to a .tlog; flushes at most once a second (and on close)."""

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._f = open(self.path, "ab")
        self._flushed = time.monotonic()
        self.frames = 0

    def write(self, frame: bytes | bytearray, t: float | None = None) -> None:
        self._f.write(_STAMP.pack(int((time.time() if t is None else t) * 1e6)))
        self._f.write(frame)
        self.frames += 1
        if time.monotonic() - self._flushed > 1.0:
            self.flush()

    def flush(self) -> None:
        if not self._f.closed:
            self._f.flush()
            self._flushed = time.monotonic()

    def close(self) -> None:
        if not self._f.closed:
            self._f.close()


def read_tlog(path: str | Path) -> Iterator[tuple[float, Any]]:
    """(unix time, message) for every frame of a .tlog, decoded with the acw dialect
    (signatures are not checked)."""
    parser = mavlink.MAVLink(None)
    parser.robust_parsing = True
    data = Path(path).read_bytes()
    i = 0
    while i + 8 < len(data):
        (usec,) = _STAMP.unpack_from(data, i)
        i += 8
        start = i
        if data[i] == 0xFD and i + 10 <= len(data):
            length = 12 + data[i + 1] + (13 if data[i + 2] & 1 else 0)
        elif data[i] == 0xFE and i + 6 <= len(data):
            length = 8 + data[i + 1]
        else:
            break
        frame = data[start:start + length]
        i += length
        msgs = parser.parse_buffer(frame) or []
        for m in msgs:
            yield usec / 1e6, m


def use_acw_dialect_in_mavutil() -> None:
    """Make pymavlink.mavutil decode with the acw dialect (e.g. before
    `mavutil.mavlink_connection("run.tlog")`), as `mavutil.set_dialect` would for a bundled one.
    Later set_dialect calls (mavutil makes one when it meets a MAVLink 2 frame, mavlogdump one
    for its --dialect) keep the acw dialect: it includes common.xml anyway."""
    import os

    from pymavlink import mavutil

    os.environ["MAVLINK20"] = "1"
    mavutil.mavlink = mavlink
    mavutil.current_dialect = "acw"
    mavutil.set_dialect = lambda *a, **k: None


def main(argv: list[str] | None = None) -> None:
    """mavlogdump with the acw dialect: `python -m acw.link.dump run.tlog --types ACW_TASK_RESULT`."""
    import runpy
    import sys

    use_acw_dialect_in_mavutil()
    sys.argv = ["mavlogdump.py", *(sys.argv[1:] if argv is None else argv)]
    runpy.run_module("pymavlink.tools.mavlogdump", run_name="__main__")
