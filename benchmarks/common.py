"""What every benchmark reports besides its numbers: the machine, when, how to rerun it.

Timings only compare on the same machine under the same load, so each results file opens
with the CPU, cores, Python, load average, date and the command that reproduces it.
"""

from __future__ import annotations

import math
import os
import platform
import sys
from collections.abc import Sequence
from datetime import UTC, datetime
from pathlib import Path


def cpu_model() -> str:
    """The CPU's model name (/proc/cpuinfo), else whatever platform knows."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def load_average() -> float:
    """The 1-minute load average (NaN where the OS has none)."""
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


def machine(load_before: float | None = None) -> str:
    """CPU model, logical CPUs, OS, Python, and the load average now (and before, if given)."""
    load = f"load average {load_before:.1f} before, {load_average():.1f} after" if load_before is not None \
        else f"load average {load_average():.1f}"
    return (f"{cpu_model()}, {os.cpu_count()} logical CPUs, {platform.system()} {platform.release()}, "
            f"Python {platform.python_version()}; {load}")


def utc_date(when: datetime | None = None) -> str:
    return f"{when or datetime.now(UTC):%Y-%m-%d %H:%M} UTC"


def percentile(xs: Sequence[float], q: float) -> float:
    """The q-th percentile (0..100) by nearest rank; NaN for no samples."""
    if not xs:
        return math.nan
    s = sorted(xs)
    return s[min(len(s) - 1, max(0, round(q / 100 * (len(s) - 1))))]


def command(module: str, argv: Sequence[str] | None = None) -> str:
    """The command line that reproduces this run: `python -m MODULE ARGS` (ARGS: sys.argv's)."""
    args = list(sys.argv[1:] if argv is None else argv)
    return " ".join(["python", "-m", module, *args])


def header(title: str, cmd: str, *, load_before: float | None = None, machine_note: str = "",
           started: datetime | None = None, notes: Sequence[str] = ()) -> list[str]:
    """The opening lines of a results file: title, date, machine, command, then `notes` as items."""
    return [f"# {title}", "", f"- date: {utc_date(started)}", f"- machine: {machine(load_before)}{machine_note}",
            f"- command: `{cmd}`", *(f"- {n}" for n in notes), ""]


def keep_other_sections(path: Path, lines: list[str]) -> list[str]:
    """`lines` followed by the `## ` sections of the file at `path` that `lines` does not have
    (by heading up to its first parenthesis or digit): another benchmark's results, and the
    dated before/after comparisons, survive a rerun."""
    def key(heading: str) -> str:
        return heading.split("(")[0].rstrip(" 0123456789×").strip()

    own = {key(x) for x in lines if x.startswith("## ")}
    old = path.read_text().splitlines() if path.exists() else []
    out, keep = list(lines), False
    for line in old:
        if line.startswith("## "):
            keep = key(line) not in own
            if keep and out and out[-1].strip():
                out.append("")
        if keep:
            out.append(line)
    return out


def write_results(path: Path, lines: Sequence[str] | str) -> None:
    """Write a results markdown file (its folder made if needed) and say where."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(lines if isinstance(lines, str) else "\n".join(lines) + "\n")
    print(f"wrote {path}")
