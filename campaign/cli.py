"""`acw campaign FILE...` and `acw demo`: scripted SITL campaigns and the bundled demo."""

from __future__ import annotations

import argparse
import asyncio
import json
import signal
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from acw import paths
from acw.cliutil import positive_float

if TYPE_CHECKING:
    from campaign.model import Scenario
    from campaign.report import RunResult
    from campaign.runner import Runner


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "campaign", help="run scripted SITL test campaigns (missions/*.yaml) and write reports",
        description="Start the stub, one companion per vehicle and the GCS as separate processes, play each "
                    "scenario's timeline of operator actions and faults, check its expectations and the "
                    "invariants, and write a report (report.json, report.md, PNG plots, every process's logs). "
                    "Every file is checked before anything starts. Exit 0 only if every expectation and "
                    "invariant of every scenario held. Format: docs/scenarios.md.",
    )
    p.add_argument("files", nargs="+", type=Path, metavar="FILE", help="scenario files (missions/*.yaml)")
    p.add_argument("--speedup", type=positive_float, default=None, metavar="K",
                   help="sim time K times faster than the wall clock (default: each scenario's own)")
    p.add_argument("--report", type=Path, default=None, metavar="DIR",
                   help="report directory, one sub-directory per scenario (default: runs/campaign-DATE)")
    p.add_argument("--keep-going", action="store_true",
                   help="play the whole timeline even after a step fails (default: stop at the first failure)")
    p.add_argument("--port-offset", type=int, default=None, metavar="N",
                   help="use this port offset (default: a free one per run, so campaigns can run in parallel)")
    p.add_argument("--repeat", type=_positive_int, default=None, metavar="N",
                   help="play each scenario N times, run i with seed S+i (see --seed); each run reports in "
                        "DIR/NAME/run-SEED/, and DIR/NAME/summary.md sums the runs up (pass rate, closest "
                        "approaches, durations, faults, the command that replays each failing run)")
    p.add_argument("--seed", type=int, default=None, metavar="S",
                   help="the seed of the (first) run, replacing the scenario's seed: (default: it, else 0); "
                        "without --repeat, plays the one run of that seed again")
    p.add_argument("--check", action="store_true", help="only check the files and exit")
    p.add_argument("--quiet", action="store_true", help="print only each scenario's verdict")
    p.set_defaults(func=campaign_main)

    d = sub.add_parser(
        "demo", help="the bundled demo: five drones, the GCS and the companions playing the thesis's Phase II",
        description="Runs missions/phase2.yaml on the bundled world and fleet: the stub with five drones, one "
                    "companion per drone and the GCS. In a terminal it opens the dashboard; with --headless (or "
                    "without a terminal) it prints the progress and the thesis-style log. Ends by itself after "
                    "mission over.",
    )
    d.add_argument("--headless", action="store_true", help="no dashboard: print progress and the thesis-style log")
    d.add_argument("--speedup", type=positive_float, default=5.0, metavar="K",
                   help="sim time K times faster than the wall clock (default: %(default)s)")
    d.add_argument("--scenario", type=Path, default=paths.MISSIONS_DIR / "phase2.yaml", metavar="FILE",
                   help="the timeline to play (default: %(default)s)")
    d.add_argument("--report", type=Path, default=None, metavar="DIR",
                   help="where to keep the report and logs (default: runs/demo-DATE)")
    d.add_argument("--log", choices=("thesis", "progress", "all"), default="thesis",
                   help="headless output: the thesis-style lines with progress (thesis), progress only, or "
                        "every process line (default: %(default)s)")
    d.set_defaults(func=demo_main)


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {n}")
    return n


def _load_all(files: list[Path], seed: int | None = None):
    from campaign.scenario import ScenarioError, load_scenario

    scenarios, errors = [], []
    for f in files:
        try:
            scenarios.append(load_scenario(f, seed=seed))
        except ScenarioError as e:
            errors.append(str(e))
    return scenarios, errors


def _default_report(prefix: str) -> Path:
    return Path("runs") / f"{prefix}-{time.strftime('%Y%m%d-%H%M%S')}"


def _install_sigterm() -> None:
    """Ctrl-C (SIGINT) and SIGTERM cancel the run, so every process is stopped and the
    report written (also when SIGINT was inherited as ignored, as for `cmd &` in scripts)."""
    loop = asyncio.get_running_loop()
    task = asyncio.current_task()
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            loop.add_signal_handler(sig, task.cancel)  # type: ignore[union-attr]
        except (NotImplementedError, RuntimeError):
            pass


def campaign_main(args: argparse.Namespace) -> int:
    scenarios, errors = _load_all(args.files, args.seed)
    if errors:
        for e in errors:
            print(f"acw campaign: refused: {e}", file=sys.stderr)
        return 2
    names = [s.name for s in scenarios]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        print(f"acw campaign: two scenarios share the name {sorted(dup)[0]!r}; their reports would collide", file=sys.stderr)
        return 2
    if args.check:
        from campaign.chaos import describe

        for s in scenarios:
            chaos = f", {len(s.chaos.faults)} chaos faults for seed {s.seed}" if s.chaos else ""
            print(f"{s.path}: ok ({len(s.steps)} steps, {len(s.agents)} vehicles, policy {s.policy}{chaos})")
            if s.chaos:
                print("\n".join("    " + line for line in describe(s.chaos)))
        return 0
    report = args.report or _default_report("campaign")
    return asyncio.run(_campaign(scenarios, args, report))


async def _campaign(scenarios: list[Scenario], args: argparse.Namespace, report: Path) -> int:
    _install_sigterm()
    report.mkdir(parents=True, exist_ok=True)
    runs: list[tuple[RunResult, str]] = []  # every run, with its report directory under `report`
    progress = None if args.quiet else (lambda s: print(s, flush=True))
    seeded = args.repeat is not None or args.seed is not None
    for i, sc in enumerate(scenarios):
        print(f"== [{i + 1}/{len(scenarios)}] {sc.name}: {sc.path}", flush=True)
        if seeded:
            played = await _repeat(sc, args, report, runs, progress)
        else:
            played = await _once(sc, args, report / sc.name, sc.name, runs, progress) is not None
        if not played:  # interrupted: every process stopped, the reports so far written
            _summary(report, runs)
            print(f"== campaign interrupted during {sc.name}; every process stopped; report in {report}",
                  file=sys.stderr, flush=True)
            return 130
    _summary(report, runs)
    passed = sum(r.verdict == "pass" for r, _ in runs)
    ok = passed == len(runs)
    what = "runs" if seeded else "scenarios"
    print(f"== campaign {'PASSED' if ok else 'FAILED'}: {passed}/{len(runs)} {what} passed; report in {report}", flush=True)
    return 0 if ok else 1


async def _once(sc: Scenario, args: argparse.Namespace, out: Path, rel: str, runs: list[tuple[RunResult, str]],
                progress: Any) -> RunResult | None:
    """One run into `out`; None if it was interrupted (Ctrl-C / SIGTERM)."""
    from campaign.runner import RunOptions, run_scenario

    opts = RunOptions(report_dir=out, speedup=args.speedup, keep_going=args.keep_going,
                      port_offset=args.port_offset, progress=progress)
    try:
        r = await run_scenario(sc, opts)
    except asyncio.CancelledError:
        # The runner has stopped every process and written its report.
        return None
    runs.append((r, rel))
    print(f"== {sc.name}{f' seed {sc.seed}' if rel != sc.name else ''}: {r.verdict.upper()} — "
          f"{r.passed_steps}/{len(r.steps)} steps passed, {len(r.violations)} invariant violation(s), "
          f"{_closest(r)}{r.wall_seconds:.0f} s wall" + (f" — {r.error}" if r.error else "")
          + f"  [{out / 'report.md'}]", flush=True)
    return r


def _closest(r: RunResult) -> str:
    parts = []
    if r.chaos:
        parts.append(f"{sum(1 for f in r.chaos if f.get('injected') is not None)} faults")
    if r.min_separation_seen is not None:
        parts.append(f"closest vehicles {r.min_separation_seen:.2f} m")
    if r.min_human_distance_seen is not None:
        parts.append(f"closest human {r.min_human_distance_seen:.2f} m")
    parts.append(f"{r.sim_seconds:.0f} s sim")
    return ", ".join(parts) + ", "


async def _repeat(sc: Scenario, args: argparse.Namespace, report: Path, runs: list[tuple[RunResult, str]],
                  progress: Any) -> bool:
    """The scenario N times (--repeat), run i with seed S+i, then its summary; False if interrupted."""
    from campaign import summary
    from campaign.scenario import load_scenario

    n = args.repeat or 1
    first = sc.seed  # --seed, else the file's seed: (already applied when it was loaded)
    extra = (["--speedup", f"{args.speedup:g}"] if args.speedup else []) + (["--keep-going"] if args.keep_going else [])
    rows = []
    interrupted = False
    for k in range(n):
        seed = first + k
        run_sc = sc if k == 0 else load_scenario(sc.path, seed=seed)  # checked already: same file
        rel = f"{sc.name}/run-{seed}"
        # Many runs: one line per run (each run's steps are in its report).
        r = await _once(run_sc, args, report / rel, rel, runs, progress if n == 1 else None)
        if r is None:
            interrupted = True
            break
        rows.append(summary.run_row(r, summary.reproduce_command(str(sc.path), seed, extra), f"run-{seed}"))
    if rows:
        s = summary.summarize(sc.name, str(sc.path), rows)
        summary.write(report / sc.name, s)
        for line in summary.printed(s):
            print(line, flush=True)
        print(f"   summary: {report / sc.name / 'summary.md'}", flush=True)
    return not interrupted


def _summary(report: Path, runs: list[tuple[RunResult, str]]) -> None:
    rows: list[dict[str, Any]] = [{"scenario": r.scenario, "seed": r.seed, "verdict": r.verdict, "steps": len(r.steps),
                                   "passed": r.passed_steps, "violations": len(r.violations), "wall_s": r.wall_seconds,
                                   "sim_s": r.sim_seconds, "speedup": r.speedup, "error": r.error, "report": rel}
                                  for r, rel in runs]
    (report / "summary.json").write_text(json.dumps(rows, indent=2))
    lines = ["# Campaign summary", "", "| scenario | seed | verdict | steps passed | violations | wall (s) | sim (s) |",
             "|---|---|---|---|---|---|---|"]
    lines += [f"| [{r['scenario']}]({r['report']}/report.md) | {r['seed']} | {r['verdict'].upper()} | {r['passed']}/{r['steps']} "
              f"| {r['violations']} | {r['wall_s']:.0f} | {r['sim_s']:.0f} |" for r in rows]
    (report / "summary.md").write_text("\n".join(lines) + "\n")


# ---------------------------------------------------------------------- demo

THESIS_LINE_MARKERS = ("[/task_planner]", "/agent]", "[ INFO]", "[ WARN]", "[ERROR]")


def demo_main(args: argparse.Namespace) -> int:
    from campaign.scenario import ScenarioError, load_scenario

    try:
        sc = load_scenario(args.scenario)
    except ScenarioError as e:
        print(f"acw demo: {e}", file=sys.stderr)
        return 2
    report = args.report or _default_report("demo")
    dashboard = not args.headless and sys.stdin.isatty() and sys.stdout.isatty()
    return asyncio.run(_demo(sc, args, report, dashboard))


async def _demo(sc: Scenario, args: argparse.Namespace, report: Path, dashboard: bool) -> int:
    from campaign.runner import Runner, RunOptions

    _install_sigterm()
    report.mkdir(parents=True, exist_ok=True)
    log_file = open(report / "demo-progress.log", "w")

    def progress(text: str) -> None:
        log_file.write(text + "\n")
        log_file.flush()
        if not dashboard:
            print(text, flush=True)

    printing: dict[str, bool] = {}

    def console(proc: str, line: str) -> None:
        if dashboard or args.log == "progress":
            return
        # Thesis-style lines, with the indented continuation lines of the allocation blocks.
        show = args.log == "all" or any(m in line for m in THESIS_LINE_MARKERS) or (
            line.startswith(" ") and printing.get(proc, False))
        printing[proc] = show
        if show:
            print(line if proc == "gcs" or "/agent]" in line or line.startswith(" ") else f"[{proc}] {line}", flush=True)

    if not dashboard:
        print(f"acw demo: {sc.description or sc.name}\n  speedup {args.speedup:g}x; report and logs in {report}\n", flush=True)
    runner = Runner(sc, RunOptions(report_dir=report, speedup=args.speedup, keep_going=True,
                                   progress=progress, console=console))
    run = asyncio.create_task(runner.run())
    dash = None
    if dashboard:
        dash = asyncio.create_task(_dashboard(runner))
    try:
        result = await run
    except asyncio.CancelledError:
        run.cancel()
        try:
            await run
        except (asyncio.CancelledError, Exception):
            pass
        print("\nacw demo: interrupted; every process stopped", file=sys.stderr, flush=True)
        return 130
    finally:
        if dash is not None:
            dash.cancel()
            try:
                await dash
            except (asyncio.CancelledError, Exception):
                pass
        log_file.close()
    print(f"\nacw demo: {result.verdict.upper()} — {result.passed_steps}/{len(result.steps)} steps as the thesis "
          f"describes, {len(result.violations)} invariant violation(s), {result.wall_seconds:.0f} s wall."
          + (f" Aborted: {result.error}" if result.error else ""), flush=True)
    for v in result.violations:
        print(f"  invariant {v['invariant']} at {v['t']:.1f} s: {v['detail']}", flush=True)
    print(f"  report: {report / 'report.md'}", flush=True)
    # The demo is a showcase: it succeeds when it ran to the end; the verdict is in the report.
    return 1 if result.error else 0


async def _dashboard(runner: Runner) -> None:
    """Open `acw dashboard` on this terminal once the GCS answers; close it when the run ends."""
    while not runner.gcs_up():
        await asyncio.sleep(0.2)
    argv = [sys.executable, "-m", "acw_cli", "dashboard", "--gcs", f"127.0.0.1:{runner.fleet.gcs_port}",
            "--key", str(runner.files.key)]
    proc = await asyncio.create_subprocess_exec(*argv)
    try:
        await proc.wait()
    except asyncio.CancelledError:
        if proc.returncode is None:
            proc.terminate()
            try:
                await asyncio.wait_for(proc.wait(), 5)
            except TimeoutError:
                proc.kill()
        raise
