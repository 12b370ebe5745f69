"""Plays one scenario against real processes and decides pass or fail.

A run: lease a port offset, write the run's fleet file, signing key and (for a scenario with
a `flight:` header) planner config, start the stub
(with an extra output to the runner's telemetry listener), the GCS and one companion per
vehicle (each behind its own relay flow, netem.py), then play the timeline step by step in
sim time while background tasks keep the observation fresh (GCS status, journals, console
logs, telemetry) and check the invariants. Whatever happens — a failed step, an exception,
Ctrl-C — every process is stopped and the report is written.
"""

from __future__ import annotations

import asyncio
import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from acw.config import fleet_to_dict, load_fleet, with_port_offset
from acw.simclock import SimClock
from campaign import actions, commands
from campaign.conditions import check
from campaign.context import Aborted, RunContext
from campaign.control import BATTERY_MODE, GcsControl, StubControl
from campaign.logs import JsonTail, Tail
from campaign.model import ChaosFault, Condition, Scenario, ScenarioStep
from campaign.netem import Relay
from campaign.observe import Observation
from campaign.ports import PortLease, lease
from campaign.processes import Supervisor
from campaign.report import CheckResult, RunResult, StepResult, write_report
from campaign.telemetry import Telemetry

__all__ = ["Aborted", "RunOptions", "Runner", "run_scenario", "write_planner"]

# Wall-clock bounds for start-up: how long processes may take to import and bind.
STARTUP_WALL = 60.0
# Sim seconds the GCS and companions get to exit by themselves after mission over, when
# the timeline ends before they have.
EXIT_GRACE = 120.0
# Exit codes of a process stopped by the runner that count as a clean stop.
CLEAN_STOP = {0, -2, -15, 130, 143}


@dataclass
class RunOptions:
    report_dir: Path
    speedup: float | None = None  # None: the scenario's
    keep_going: bool = False
    port_offset: int | None = None
    progress: Callable[[str], None] | None = print
    status_period: float = 0.2  # wall seconds between GCS status polls
    console: Callable[[str, str], None] | None = None  # (process, line) for live logs (demo)


@dataclass
class Rig:
    """What start-up builds for the run and everything after it uses: the runner's clock, its
    telemetry listener, the observation, the relay, the two GCS clients and the stub's SIM_*
    control. Built (not yet started) in one go, so teardown knows it exists as a whole; each
    part's close copes with a part that was never started."""

    clock: SimClock
    telemetry: Telemetry
    stub: StubControl
    obs: Observation
    relay: Relay
    gcs: GcsControl  # the operator's client, used by the timeline's actions
    poller: GcsControl  # the status poller's own client


class Runner:
    def __init__(self, scenario: Scenario, opts: RunOptions) -> None:
        self.sc = scenario
        self.opts = opts
        self.speedup = opts.speedup or scenario.speedup
        self.out = Path(opts.report_dir)
        self.files = commands.RunFiles(self.out)
        self.lease: PortLease | None = None
        self.fleet = scenario.fleet
        self.result = RunResult(
            scenario=scenario.name, file=str(scenario.path), description=scenario.description,
            policy=scenario.policy, speedup=self.speedup, seed=scenario.seed, port_offset=0,
            started=time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        )
        self.sup = Supervisor(self.files.logs)
        self._rig: Rig | None = None  # None until start-up has built it (see `rig`)
        self.context: RunContext | None = None  # what the timeline's actions act on, once started
        self._bg: list[asyncio.Task] = []
        # The processes' console logs and journals, read as they grow (missing files read as empty).
        agents = scenario.agents
        self._tails: list[tuple[str, Tail]] = [("gcs", Tail(self.files.log("gcs")))] + [
            (a, Tail(self.files.log(a))) for a in agents]
        self._agent_journals = [(a, JsonTail(self.files.journal(a))) for a in agents]
        self._gcs_journal = JsonTail(self.files.journal("gcs"))
        self._stub_journal = JsonTail(self.files.journal("stub"))
        self._t0_wall = 0.0
        self._t0 = 0.0  # the runner clock's reading at the timeline's 0
        # The GCS as the operator's counterpart: actions that talk to it hold the lock, and
        # wait while a chaos fault has it down (cleared by a chaos kill_gcs, set again once
        # the chaos restart_gcs has it answering), so a chaos kill never cuts a call short.
        self._gcs_lock = asyncio.Lock()
        self._gcs_free = asyncio.Event()
        self._gcs_free.set()
        self._chaos_played = 0

    # ------------------------------------------------------------------ helpers
    @property
    def rig(self) -> Rig:
        """The run's rig, for the code that runs once start-up has built it (background tasks,
        steps); only teardown, which may follow a start-up that failed early, reads `_rig`."""
        if self._rig is None:
            raise RuntimeError("the rig is used before start-up built it")
        return self._rig

    def now(self) -> float:
        """Sim seconds since the timeline's 0 (negative during start-up)."""
        return self._rig.clock.now() - self._t0 if self._rig else 0.0

    def gcs_up(self) -> bool:
        """Whether the GCS has answered a status request yet (the demo's dashboard waits for it)."""
        return self._rig is not None and self._rig.obs.gcs_up

    def say(self, text: str) -> None:
        if self.opts.progress:
            self.opts.progress(text)

    def progress_line(self, res: StepResult) -> str:
        r = self.result
        passed = sum(1 for s in r.steps if s.verdict == "pass")
        failed = sum(1 for s in r.steps if s.verdict in ("fail", "error"))
        mark = {"pass": "ok  ", "fail": "FAIL", "error": "ERR ", "skipped": "skip"}[res.verdict]
        viol = len(self._rig.obs.violations) if self._rig else 0
        if res.kind == "chaos":
            total = len(self.sc.chaos.steps) if self.sc.chaos else 0
            count = f"chaos {self._chaos_played:>3}/{total}"
        else:
            count = f"{res.index + 1:>3}/{len(self.sc.steps)}"
        text = (f"[{self.sc.name} {self.now():7.1f} s] {count} {mark} "
                f"{res.description}  (pass {passed}, fail {failed}, invariants {'ok' if not viol else viol})")
        if res.verdict != "pass" and res.detail:
            text += f"\n        {res.detail}"
        return text

    # ------------------------------------------------------------------ run
    async def run(self) -> RunResult:
        wall0 = time.monotonic()
        try:
            await self._setup()
            await self._play()
            await self._finish_mission()
        except Aborted as e:
            self.result.error = str(e)
            self.say(f"[{self.sc.name}] aborted: {e}")
        except asyncio.CancelledError:
            self.result.error = "interrupted (Ctrl-C)"
            self.say(f"[{self.sc.name}] interrupted: stopping every process")
            await self._teardown(wall0)
            raise
        except Exception as e:  # a runner bug must still stop the processes and report
            import traceback

            self.result.error = f"{type(e).__name__}: {e}"
            (self.out / "runner-error.txt").write_text(traceback.format_exc())
            self.say(f"[{self.sc.name}] runner error: {e}")
        await self._teardown(wall0)
        return self.result

    async def _setup(self) -> None:
        self.files.make()
        n = len(self.sc.fleet.vehicles)
        self.lease = lease(n, self.opts.port_offset)
        off = self.lease.offset
        self.result.port_offset = off
        self.fleet = with_port_offset(self.sc.fleet, off)
        self.files.fleet.write_text(
            f"# Written by acw campaign for this run (port offset {off}).\n"
            + yaml.safe_dump(fleet_to_dict(self.fleet), sort_keys=False))
        # What the processes will read (a vehicle subset is renumbered from instance 0).
        self.fleet = load_fleet(self.files.fleet, self.sc.world)
        planner = write_planner(self.files, self.sc)
        from acw.link.keys import ensure_key, load_key

        ensure_key(self.files.key)
        key = load_key(self.files.key)
        # The runner's clock starts now; processes are started within a few wall seconds.
        rig = self._rig = self._build_rig(key)
        tport = await rig.telemetry.start()
        relay_ports = {a: await rig.relay.add(a) for a in self.sc.agents}
        sc, k = self.sc, self.speedup
        env = {"ACW_KEY": str(self.files.key), "PYTHONUNBUFFERED": "1"}
        self.sup.add("stub", commands.stub_argv(self.files, sc.world_path, planner, k, [f"127.0.0.1:{tport}"]), env)
        self.sup.add("gcs", commands.gcs_argv(self.files, sc.world_path, planner, k, sc.policy, sc.auto_permit_after), env)
        for a in sc.agents:
            self.sup.add(a, commands.agent_argv(self.files, a, sc.world_path, planner, k, relay_ports[a]), env)

        self.say(f"[{sc.name}] port offset {off}, speedup {k:g}x, report in {self.out}")
        await self.sup.start("stub")
        self._bg.append(asyncio.create_task(self._watch_exits(), name="exits"))
        await self._wait_wall(rig.telemetry.all_reporting, STARTUP_WALL, "telemetry from every vehicle of the stub")
        await self.sup.start("gcs")
        await self.wait_gcs_up()
        self._bg += [
            asyncio.create_task(self._poll_status(), name="status"),
            asyncio.create_task(self._follow_files(), name="files"),
            asyncio.create_task(self._check_invariants(), name="invariants"),
        ]
        for option, value in self.sc.stub_options.items():
            if option == "battery_mode":
                await rig.stub.set_many(self.sc.agents, "SIM_BAT_MODE", BATTERY_MODE[value])
            elif option == "packet_loss":
                await rig.stub.set_many(self.sc.agents, "SIM_PKT_LOSS", float(value))
        for a in sc.agents:
            await self.sup.start(a)
        self._bg.append(asyncio.create_task(self._open_gate(), name="gate"))
        # Sim time 0 of the timeline: everything is started. What was recorded before keeps
        # its (negative) times, so plots and events stay in order.
        self._t0 = rig.clock.now()
        rig.obs.shift(self._t0)
        self._t0_wall = time.monotonic()
        self.context = RunContext(
            scenario=sc, obs=rig.obs, gcs=rig.gcs, stub=rig.stub, relay=rig.relay, processes=self.sup,
            gcs_port=self.fleet.gcs_port, speedup=self.speedup, now=self.now, say=self.say,
            refresh=self._read_files, reconnect_gcs=self._reconnect_gcs)

    def _build_rig(self, key: bytes) -> Rig:
        """The rig's parts, built but none started: nothing is opened or bound yet."""
        clock = SimClock(self.speedup)
        telemetry = Telemetry(self.sc.world.origin, {v.sysid: v.id for v in self.fleet.vehicles}, self.now)
        # SIM_* parameters go out through the telemetry listener's socket, once it is bound.
        stub = StubControl(self.fleet, lambda: telemetry.transport, key)
        telemetry.on_param = stub.on_param_value
        gcs_port = self.fleet.gcs_port
        obs = Observation(self.sc, telemetry)
        obs.speedup = self.speedup  # journal records are dated by their wall stamps
        return Rig(
            clock=clock, telemetry=telemetry, stub=stub, obs=obs,
            relay=Relay(("127.0.0.1", gcs_port), seed=self.sc.seed),
            gcs=GcsControl("127.0.0.1", gcs_port, key, timeout=5.0),
            poller=GcsControl("127.0.0.1", gcs_port, key, timeout=2.0))

    async def _wait_wall(self, pred: Callable[[], bool], timeout: float, what: str) -> None:
        deadline = time.monotonic() + timeout
        while not pred():
            if time.monotonic() > deadline:
                raise Aborted(f"no {what} within {timeout:g} s wall (see {self.files.logs})")
            self._fail_if_dead("stub")
            await asyncio.sleep(0.1)

    def _fail_if_dead(self, name: str) -> None:
        m = self.sup.procs.get(name)
        if m and m.lives and not m.running:
            raise Aborted(f"{name} exited with code {m.returncode} during start-up (see {m.log_path})")

    async def wait_gcs_up(self, timeout: float = STARTUP_WALL) -> None:
        deadline = time.monotonic() + timeout
        while True:
            self._fail_if_dead("gcs")
            try:
                asked = self.now()
                st = await self.rig.poller.call("status")
                self.rig.obs.on_status(self.now(), st, asked=asked)
                return
            except Exception:
                await self.rig.poller.reset()
                if time.monotonic() > deadline:
                    raise Aborted(f"the GCS did not answer within {timeout:g} s wall (see {self.files.log('gcs')})") from None
                await asyncio.sleep(0.2)

    async def _reconnect_gcs(self) -> None:
        """After a GCS restart: reopen both clients and wait until it answers."""
        await self.rig.gcs.reset()
        await self.rig.poller.reset()
        await self.wait_gcs_up()

    async def _open_gate(self) -> None:
        rig = self.rig
        silent = await rig.relay.wait_spoken(self.sc.agents, STARTUP_WALL)
        if silent:
            self.say(f"[{self.sc.name}] companions not heard within {STARTUP_WALL:g} s: {', '.join(silent)}")
        wait = self.sc.agents_start_at - self.now()
        if wait > 0:
            await rig.clock.sleep(wait)
        rig.relay.open_gate()
        rig.obs.note(self.now(), "gcs", "agents join")

    # ------------------------------------------------------------------ background
    async def _poll_status(self) -> None:
        fails = 0
        while True:
            try:
                asked = self.now()
                st = await self.rig.poller.call("status")
                self.rig.obs.on_status(self.now(), st, asked=asked)
                fails = 0
            except asyncio.CancelledError:
                raise
            except Exception:
                fails += 1
                if fails >= 2:
                    self.rig.obs.on_gcs_down()
                await self.rig.poller.reset()
            await asyncio.sleep(self.opts.status_period)

    async def _follow_files(self) -> None:
        while True:
            self._read_files()
            await asyncio.sleep(0.1)

    def _read_files(self) -> None:
        t, obs = self.now(), self.rig.obs
        for name, tail in self._tails:
            for line in tail.lines():
                if line.startswith("====="):
                    continue
                if name == "gcs":
                    obs.on_gcs_line(t, line)
                else:
                    obs.on_agent_line(t, name, line)
                if self.opts.console:
                    self.opts.console(name, line)
        for rec in self._gcs_journal.records():
            obs.on_gcs_event(t, rec)
        for a, tail in self._agent_journals:
            for rec in tail.records():
                obs.on_agent_event(t, a, rec)
        for rec in self._stub_journal.records():
            obs.on_stub_event(t, rec)
            ev = rec.get("event", "")
            vid = rec.get("vehicle", "stub")
            if ev == "battery_dead" and self.sc.invariants.no_empty_battery:
                obs.violate(t, "no_empty_battery", f"{vid} battery dead (stub journal: {rec})")
            elif ev in ("battery_critical", "battery_low", "link_cut", "link_restored", "revived"):
                obs.note(t, vid, ev)
        # After every journal is read up to now: a picture and the GCS's record that its
        # waypoint was done, whichever journal was read first (campaign/images.py).
        obs.check_images(t)

    async def _check_invariants(self) -> None:
        while True:
            self.rig.obs.check_vehicles(self.now())
            await asyncio.sleep(0.1)

    async def _watch_exits(self) -> None:
        while True:
            name, life = await self.sup.exits.get()
            t = self.now()
            m = self.sup.procs[name]
            if life.killed or life.stopped:
                continue
            if life.returncode == 0 and m.must_exit_zero:
                self.say(f"[{self.sc.name} {t:7.1f} s] {name} finished cleanly (exit 0)")
                self.rig.obs.note(t, name, "exit 0")
                continue
            if self.sc.invariants.clean_exit:
                self.rig.obs.violate(t, "clean_exit", f"{name} exited unexpectedly with code {life.returncode} (log {m.log_path})")
            self.say(f"[{self.sc.name} {t:7.1f} s] {name} exited unexpectedly with code {life.returncode}")

    # ------------------------------------------------------------------ timeline
    async def _play(self) -> None:
        """The timeline, and beside it the chaos section's lanes. A failure of either ends
        both; a timeline that ends before the chaos section has played leaves the rest of the
        chaos steps unplayed (skipped: the run fails)."""
        if self.sc.chaos is None:
            await self._timeline()
            return
        timeline = asyncio.create_task(self._timeline(), name="timeline")
        chaos = asyncio.create_task(self._chaos(), name="chaos")
        try:
            await asyncio.wait({timeline, chaos}, return_when=asyncio.FIRST_EXCEPTION)
            failed = chaos.exception() if chaos.done() else None
            if failed is not None:
                raise failed
            await timeline  # its failure, if it failed
            if not chaos.done():
                left = len(self.sc.chaos.steps) - self._chaos_played
                raise Aborted(f"the timeline ended with {left} chaos step(s) not played "
                              "(wait for {chaos: done} before the end of the timeline)")
        finally:
            for task in (timeline, chaos):
                if not task.done():
                    task.cancel()
                try:
                    await task
                except (asyncio.CancelledError, Exception):
                    pass

    async def _chaos(self) -> None:
        """Every lane of the chaos section at once, each lane's faults one after the other."""
        chaos = self.sc.chaos
        assert chaos is not None
        lanes: dict[str, list[ChaosFault]] = {}
        for f in chaos.faults:
            lanes.setdefault(f.lane, []).append(f)
        obs = self.rig.obs
        obs.chaos_progress = f"0/{len(chaos.steps)} chaos steps played"
        tasks = [asyncio.create_task(self._lane(faults), name=f"chaos {lane}") for lane, faults in lanes.items()]
        try:
            await asyncio.gather(*tasks)
        except BaseException:
            for t in tasks:
                t.cancel()
            await asyncio.gather(*tasks, return_exceptions=True)
            raise
        obs.chaos_done = True
        obs.chaos_progress = f"all {len(chaos.steps)} chaos steps played"

    async def _lane(self, faults: list[ChaosFault]) -> None:
        for f in faults:
            for step in f.steps:
                res = StepResult(step.index, step.line, step.describe(), "chaos", note=f.what)
                self.result.steps.append(res)
                await self._play_step(step, res, chaos=True)
                self._chaos_played += 1
                total = len(self.sc.chaos.steps) if self.sc.chaos else 0
                self.rig.obs.chaos_progress = f"{self._chaos_played}/{total} chaos steps played"
                self.say(self.progress_line(res))
                if res.verdict != "pass" and not self.opts.keep_going:
                    raise Aborted(f"chaos fault {f.number} ({f.what}), step at line {step.line} "
                                  f"{res.verdict}: {res.detail}")

    async def _play_step(self, step: ScenarioStep, res: StepResult, chaos: bool = False) -> None:
        """One step, its verdict and end time in `res` (an interrupted step is marked so)."""
        try:
            await self._step(step, res, chaos)
        except asyncio.CancelledError:
            res.verdict, res.detail = "skipped", "interrupted: the run was stopped during this step"
            res.end = round(self.now(), 2)
            raise
        except Aborted:
            raise
        except (ConnectionError, TimeoutError, OSError) as e:
            res.verdict, res.detail = "error", f"{type(e).__name__}: {e}"
        res.end = round(self.now(), 2)

    async def _perform(self, step: ScenarioStep, chaos: bool) -> str:
        """Do a step's action; an action that talks to the GCS waits while a chaos fault has
        it down, and a chaos kill of the GCS waits for such an action to finish."""
        assert self.context is not None and step.action is not None, "actions run after start-up"
        if self._needs_gcs(step, chaos):
            while True:
                await self._gcs_free.wait()
                async with self._gcs_lock:
                    if not self._gcs_free.is_set():
                        continue  # a chaos kill came first: wait for its restart
                    detail = await actions.perform(self.context, step.action, step.args)
                    if chaos and step.action == "kill_gcs":
                        self._gcs_free.clear()
                    return detail
        try:
            return await actions.perform(self.context, step.action, step.args)
        finally:
            if chaos and step.action == "restart_gcs":
                self._gcs_free.set()  # answering again (or the step failed: nothing waits for ever)

    @staticmethod
    def _needs_gcs(step: ScenarioStep, chaos: bool) -> bool:
        """The step's action waits for a GCS that a chaos fault has down (see _perform)."""
        if step.action is None:
            return False
        return actions.ACTIONS[step.action].uses_gcs or (chaos and step.action == "kill_gcs")

    async def _timeline(self) -> None:
        for step in self.sc.steps:
            kind = "action" if step.action else ("expect" if step.expect else "wait")
            res = StepResult(step.index, step.line, step.describe(), kind, note=step.note)
            self.result.steps.append(res)
            await self._play_step(step, res)
            self.say(self.progress_line(res))
            if res.verdict != "pass" and not self.opts.keep_going:
                raise Aborted(f"step {step.index + 1} (line {step.line}) {res.verdict}: {res.detail}")
            if self.now() > self.sc.time_limit:
                raise Aborted(f"time limit of {self.sc.time_limit:g} s sim reached")

    async def _sleep_until(self, t: float) -> None:
        left = t - self.now()
        if left > 0:
            await self.rig.clock.sleep(left)

    async def _step(self, step: ScenarioStep, res: StepResult, chaos: bool = False) -> None:
        if step.at is not None:
            await self._sleep_until(step.at)
        elif step.after is not None:
            await self.rig.clock.sleep(step.after)
        if self._needs_gcs(step, chaos):
            await self._gcs_free.wait()  # started when it can act, not while the GCS is down
        res.start = round(self.now(), 2)
        res.verdict = "pass"
        if step.wait_until is not None:
            ok, cr = await self._wait_for(step.wait_until, step.timeout)
            res.checks.append(cr)
            if not ok:
                res.verdict, res.detail = "fail", f"not within {step.timeout:g} s: {cr.detail}"
                return
            res.detail = cr.detail
        if step.action:
            detail = await self._perform(step, chaos)
            if detail.startswith("!"):
                res.verdict, res.detail = "error", detail[1:]
            else:
                res.detail = detail
        if step.expect:
            results = await asyncio.gather(*(self._wait_for(c, step.within) for c in step.expect))
            res.checks += [cr for _, cr in results]
            bad = [cr for ok, cr in results if not ok]
            if bad:
                res.verdict = "fail"
                res.detail = "; ".join(f"{cr.condition}: {cr.detail}" for cr in bad)
            else:
                res.detail = "; ".join(cr.detail for cr in res.checks)

    async def _wait_for(self, cond: Condition, within: float) -> tuple[bool, CheckResult]:
        """Wait until the condition holds (latched at the first moment it does) or time runs out."""
        deadline = self.now() + within
        while True:
            self._read_files()
            ok, detail = check(cond, self.rig.obs, self.sup)
            if ok or self.now() >= deadline:
                return ok, CheckResult(cond.describe(), "pass" if ok else "fail", detail, round(self.now(), 2), cond.line)
            if self.now() > self.sc.time_limit:
                return False, CheckResult(cond.describe(), "fail", detail + " (time limit)", round(self.now(), 2), cond.line)
            await asyncio.sleep(min(0.05, max(0.01, 0.5 / self.speedup)))

    # ------------------------------------------------------------------ end
    async def _finish_mission(self) -> None:
        """After mission over, give the GCS and companions time to exit by themselves."""
        if self.context is None or not self.context.mission_over_sent:
            return
        names = ["gcs"] + list(self.sc.agents)
        deadline = self.now() + EXIT_GRACE
        while any(self.sup.procs[n].running for n in names) and self.now() < deadline:
            await asyncio.sleep(0.1)
        for n in names:
            m = self.sup.procs[n]
            if m.running and self.sc.invariants.clean_exit:
                self.rig.obs.violate(self.now(), "clean_exit", f"{n} still running {EXIT_GRACE:g} s after mission over")

    async def _teardown(self, wall0: float) -> None:
        """Stop whatever start-up got to start (it may have failed half-way), then report."""
        rig = self._rig
        for t in self._bg:
            t.cancel()
        for t in self._bg:
            try:
                await t
            except (asyncio.CancelledError, Exception):
                pass
        self._bg.clear()
        order = list(self.sc.agents) + ["gcs", "stub"]
        try:
            await self.sup.stop_all(order, timeout=5.0)
        except BaseException:
            self.sup.kill_all_now()
            raise
        finally:
            if rig is not None:
                for c in (rig.gcs, rig.poller):
                    try:
                        await c.close()
                    except Exception:
                        pass
                self.result.stats["relay"] = rig.relay.stats()
                rig.relay.close()
                self.result.stats["telemetry_frames"] = rig.telemetry.frames
                rig.telemetry.close()
            if self.lease:
                self.lease.release()
        if rig is not None:
            self._read_files()
            rig.obs.close(self.now())
            # A process the runner stopped must have stopped cleanly.
            for name, m in self.sup.procs.items():
                for life in m.lives:
                    if life.stopped and life.returncode not in CLEAN_STOP and self.sc.invariants.clean_exit:
                        rig.obs.violate(self.now(), "clean_exit", f"{name} did not stop cleanly when asked (code {life.returncode})")
        self._verdict(wall0)
        if rig is not None:
            if rig.obs.gcs_status:  # the GCS's last word, for post-mortems (drain ratios, reasons)
                (self.out / "gcs-status-last.json").write_text(json.dumps(rig.obs.gcs_status, indent=1, default=str))
            write_report(self.out, self.result, self.sc, rig.obs)

    def _verdict(self, wall0: float) -> None:
        r = self.result
        r.wall_seconds = round(time.monotonic() - wall0, 2)
        r.sim_seconds = round(self.now(), 2)
        ran = {s.index for s in r.steps}
        for step in self.sc.steps:
            if step.index not in ran:
                r.steps.append(StepResult(step.index, step.line, step.describe(),
                                          "action" if step.action else ("expect" if step.expect else "wait"),
                                          verdict="skipped", note=step.note))
        if self.sc.chaos is not None:
            for f in self.sc.chaos.faults:
                for step in f.steps:
                    if step.index not in ran:
                        r.steps.append(StepResult(step.index, step.line, step.describe(), "chaos",
                                                  verdict="skipped", note=f.what))
        r.steps.sort(key=lambda s: s.index)
        r.chaos = chaos_record(self.sc, r.steps)
        if self._rig is not None:
            r.violations = [vars(v) for v in self._rig.obs.violations]
        r.processes = [
            {"name": n, "starts": len(m.lives), "log": str(m.log_path.relative_to(self.out)) if m.log_path.is_relative_to(self.out) else str(m.log_path),
             "exits": [("killed -9" if life.killed else ("stopped " if life.stopped else "") + str(life.returncode))
                       for life in m.lives]}
            for n, m in self.sup.procs.items()
        ]
        all_ran = all(s.verdict == "pass" for s in r.steps)
        r.verdict = "pass" if all_ran and not r.violations and not r.error else "fail"


def chaos_record(sc: Scenario, steps: list[StepResult]) -> list[dict[str, Any]]:
    """The chaos section's faults as played, for the report: when each was scheduled, injected
    (its first step began) and ended (its last step did: the restart, the restore, the walk's
    last hop), and whether every step passed."""
    if sc.chaos is None:
        return []
    by_index = {s.index: s for s in steps}
    out = []
    for f in sc.chaos.faults:
        played = [by_index[s.index] for s in f.steps if s.index in by_index]
        verdicts = [p.verdict for p in played]
        verdict = next((v for v in ("error", "fail", "skipped") if v in verdicts), "pass") if played else "skipped"
        first, last = (played[0], played[-1]) if played else (None, None)
        out.append({
            "number": f.number, "kind": f.kind, "target": f.target, "lane": f.lane, "at": f.at,
            "duration": f.duration, "what": f.what, "line": f.line,
            "injected": first.start if first else None,
            "ended": last.end if last and last.verdict != "skipped" else None,
            "verdict": verdict,
        })
    return out


def write_planner(files: commands.RunFiles, sc: Scenario) -> Path:
    """The planner config every process of the run reads: the scenario's planner_config file
    itself, or, when the header has `flight:` or `shared_pads:`, that file's data with the
    override merged (checked when the scenario was loaded) written to the run directory as
    planner.yaml."""
    if sc.planner_data is None:
        return sc.planner_path
    given = ", ".join(f"{k}: {v}" for k, v in (sc.flight_override or {}).items())
    what = f"the flight: override of {sc.path} ({given})" if sc.flight_override else f"the header of {sc.path}"
    files.planner.write_text(
        f"# Written by acw campaign for this run: {sc.planner_path}\n"
        f"# with {what}; shared_pads: {str(sc.planner.shared_pads).lower()}.\n"
        + yaml.safe_dump(sc.planner_data, sort_keys=False))
    return files.planner


async def run_scenario(scenario: Scenario, opts: RunOptions) -> RunResult:
    return await Runner(scenario, opts).run()
