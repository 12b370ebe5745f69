"""The process supervisor of a campaign run: stub, companions and GCS as real OS processes.

Why a supervisor of its own: a campaign kills and restarts processes on purpose (kill -9
of a companion or of the GCS), so it must tell an intended death from a crash, keep each
process's output in the report directory across restarts, and leave nothing running when
the run ends, fails or is interrupted with Ctrl-C.

Each child runs in its own session (process group): `kill -9` of a companion also kills
anything it spawned (a real drone computer dying takes everything on it down, and a
restarted companion needs its ports free), and Ctrl-C in the terminal reaches only the runner,
which then stops every child in order. On Linux the children also get PR_SET_PDEATHSIG so
that even a runner killed with -9 does not leave them behind.
"""

from __future__ import annotations

import asyncio
import ctypes
import os
import signal
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO


def _die_with_parent() -> None:  # pragma: no cover - runs in the child before exec
    try:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except OSError:
        pass


@dataclass
class Life:
    """One start of a process: when, how it ended, and whether the runner ended it."""

    started: float  # wall clock (time.time)
    pid: int
    ended: float | None = None
    returncode: int | None = None
    killed: bool = False  # kill -9 by the runner (expected death)
    stopped: bool = False  # stopped by the runner at the end of the run


@dataclass
class Managed:
    """A named child (e.g. `stub`, `gcs`, `uav_3`) that can be started several times."""

    name: str
    argv: list[str]
    env: dict[str, str]
    log_path: Path
    cwd: Path | None = None
    must_exit_zero: bool = False  # set on mission over: this process should exit 0 by itself
    lives: list[Life] = field(default_factory=list)
    proc: asyncio.subprocess.Process | None = None
    _log: IO[bytes] | None = None
    _waiter: asyncio.Task | None = None

    @property
    def running(self) -> bool:
        return self.proc is not None and self.proc.returncode is None

    @property
    def returncode(self) -> int | None:
        return self.lives[-1].returncode if self.lives else None

    @property
    def pid(self) -> int | None:
        return self.proc.pid if self.proc else None

    def unexpected_exit(self) -> Life | None:
        """The first life that ended without the runner asking, other than a clean exit 0
        after it was told to finish (mission over)."""
        for life in self.lives:
            if life.ended is None or life.killed or life.stopped:
                continue
            if life.returncode == 0 and self.must_exit_zero:
                continue
            return life
        return None


class Supervisor:
    """Starts, kills, restarts and finally stops the processes of one run."""

    def __init__(self, log_dir: Path, *, echo: bool = False) -> None:
        self.log_dir = Path(log_dir)
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.procs: dict[str, Managed] = {}
        self.echo = echo
        self.exits: asyncio.Queue[tuple[str, Life]] = asyncio.Queue()

    def add(self, name: str, argv: Sequence[str], env: dict[str, str] | None = None, cwd: Path | None = None) -> Managed:
        full_env = dict(os.environ)
        full_env.update(env or {})
        full_env.setdefault("PYTHONUNBUFFERED", "1")
        m = Managed(name, list(argv), full_env, self.log_dir / f"{name}.log", cwd)
        self.procs[name] = m
        return m

    async def start(self, name: str) -> Managed:
        m = self.procs[name]
        if m.running:
            raise RuntimeError(f"{name} is already running (pid {m.pid})")
        m._log = open(m.log_path, "ab")
        header = f"\n===== {time.strftime('%H:%M:%S')} start {name}: {' '.join(m.argv)}\n"
        m._log.write(header.encode())
        m._log.flush()
        m.proc = await asyncio.create_subprocess_exec(
            *m.argv, stdin=asyncio.subprocess.DEVNULL, stdout=m._log, stderr=asyncio.subprocess.STDOUT,
            env=m.env, cwd=m.cwd, start_new_session=True,
            preexec_fn=_die_with_parent if sys.platform.startswith("linux") else None,
        )
        life = Life(time.time(), m.proc.pid)
        m.lives.append(life)
        m._waiter = asyncio.create_task(self._wait(m, m.proc, life), name=f"wait-{name}")
        return m

    async def _wait(self, m: Managed, proc: asyncio.subprocess.Process, life: Life) -> None:
        rc = await proc.wait()
        life.ended, life.returncode = time.time(), rc
        if m._log and m.proc is proc:
            m._log.write(f"===== {time.strftime('%H:%M:%S')} {m.name} exited with code {rc}\n".encode())
            m._log.close()
            m._log = None
        await self.exits.put((m.name, life))

    def _signal_group(self, m: Managed, sig: int) -> None:
        if m.proc is None:
            return
        try:
            os.killpg(m.proc.pid, sig)
        except ProcessLookupError:
            pass
        except PermissionError:  # pragma: no cover
            m.proc.send_signal(sig)

    async def kill9(self, name: str) -> None:
        """kill -9 the process and everything it spawned (an expected death)."""
        m = self.procs[name]
        if not m.running:
            return
        m.lives[-1].killed = True
        self._signal_group(m, signal.SIGKILL)
        await self._join(m)

    async def stop(self, name: str, timeout: float = 10.0) -> int | None:
        """Ask the process to finish (SIGINT, like Ctrl-C), then SIGTERM, then kill -9."""
        m = self.procs[name]
        if not m.running:
            return m.returncode
        m.lives[-1].stopped = True
        assert m.proc is not None
        for sig, wait in ((signal.SIGINT, timeout), (signal.SIGTERM, 3.0), (signal.SIGKILL, 3.0)):
            if sig == signal.SIGINT:
                try:
                    m.proc.send_signal(sig)
                except ProcessLookupError:
                    pass
            else:
                self._signal_group(m, sig)
            try:
                await asyncio.wait_for(asyncio.shield(m.proc.wait()), wait)
                break
            except TimeoutError:
                continue
        # Whatever the leader spawned dies with it.
        self._signal_group(m, signal.SIGKILL)
        await self._join(m)
        return m.returncode

    async def restart(self, name: str) -> Managed:
        m = self.procs[name]
        if m.running:
            await self.kill9(name)
        return await self.start(name)

    async def _join(self, m: Managed) -> None:
        if m._waiter is not None:
            try:
                await asyncio.wait_for(asyncio.shield(m._waiter), 10.0)
            except TimeoutError:  # pragma: no cover - the kernel always reaps
                pass

    async def wait_exit(self, name: str, timeout: float) -> int | None:
        """Wait (wall seconds) for a process to exit by itself; its code or None."""
        m = self.procs[name]
        if m.proc is None:
            return None
        try:
            await asyncio.wait_for(asyncio.shield(m.proc.wait()), timeout)
        except TimeoutError:
            return None
        await self._join(m)
        return m.returncode

    async def stop_all(self, order: Sequence[str] | None = None, timeout: float = 10.0) -> None:
        """Stop every running process, in `order` first (e.g. companions, GCS, stub last)."""
        names = list(order or []) + [n for n in self.procs if n not in (order or [])]
        for n in names:
            if n in self.procs and self.procs[n].running:
                await self.stop(n, timeout)

    def kill_all_now(self) -> None:
        """Synchronous last resort (atexit, signal handlers): kill -9 every group."""
        for m in self.procs.values():
            if m.running:
                if m.lives:
                    m.lives[-1].stopped = True
                self._signal_group(m, signal.SIGKILL)
