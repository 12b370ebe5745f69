"""Following files that other processes append to: console logs and JSON-lines journals.

Why polling instead of pipes: the files are also the report's artefacts, survive restarts
of their writer (a restarted GCS appends to the same journal), and can be read again after
the run; reading new bytes a few times per second costs nothing.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any


class Tail:
    """New complete lines of a file since the last call."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.pos = 0
        self.partial = b""

    def lines(self) -> Iterator[str]:
        try:
            with open(self.path, "rb") as f:
                f.seek(0, 2)
                size = f.tell()
                if size < self.pos:  # truncated or replaced: start again
                    self.pos, self.partial = 0, b""
                f.seek(self.pos)
                data = f.read()
                self.pos = f.tell()
        except FileNotFoundError:
            return
        if not data:
            return
        data = self.partial + data
        *complete, self.partial = data.split(b"\n")
        for raw in complete:
            yield raw.decode(errors="replace").rstrip("\r")


class JsonTail(Tail):
    """New JSON objects of a JSON-lines file (malformed lines are skipped)."""

    def records(self) -> Iterator[dict[str, Any]]:
        for line in self.lines():
            line = line.strip()
            if not line:
                continue
            try:
                rec = json.loads(line)
            except ValueError:
                continue
            if isinstance(rec, dict):
                yield rec
