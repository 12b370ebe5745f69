"""GCS reaction latency on loopback: `python -m benchmarks.bench_gcs`.

Measured end to end with a real `acw gcs` process (signed MAVLink, 1x sim time) and
scripted companions on the real link layer in this process:

- new task: from the intake being sent until every companion whose queue changed holds
  its new queue whole (the list transfer acknowledged on the companion side);
- battery-enough false (and true again): from the companion's message until every
  affected companion holds its new queue;
- agent killed: from the GCS declaring it lost (the beacon time-out itself excluded:
  measured from the journal's `agent_lost` record) until every affected companion holds
  its new queue.

The GCS journal says which agents each replan changed (`queue_sent` records); the
companions stamp when each version arrives. Same wall clock: one machine.
Targets: under 100 ms for 5 agents, under 500 ms for 50.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import yaml

from acw.config import fleet_to_dict, load_fleet, load_world, synthetic_fleet, with_port_offset
from acw.link.keys import generate_key, load_key
from benchmarks.common import command, cpu_model, load_average, machine, percentile, utc_date
from console.client import GcsClient
from gcs.testing import GcsProcess, ScriptedCompanion


async def settle(gcs: GcsProcess, mark: int, quiet: float = 0.3, timeout: float = 10.0) -> int:
    """Wait until the journal has had no new record for `quiet` s; returns its length."""
    last, n, t_end = time.monotonic(), gcs.mark(), time.monotonic() + timeout
    while time.monotonic() < t_end:
        await asyncio.sleep(0.05)
        m = gcs.mark()
        if m != n:
            n, last = m, time.monotonic()
        elif time.monotonic() - last > quiet:
            break
    return n


async def held_after(gcs: GcsProcess, comps: dict[str, ScriptedCompanion], mark: int, t0: float,
                     first_event: str = "plan", timeout: float = 10.0) -> float | None:
    """Latency (s) from t0 until every queue sent after `mark` is held; None if nothing was sent."""
    await gcs.wait_event(first_event, after=mark, timeout=timeout)
    end = await settle(gcs, mark)
    sent = [e for e in gcs.events()[mark:end] if e["event"] == "queue_sent"]
    if not sent:
        return None
    latest: dict[str, int] = {}
    for e in sent:
        latest[e["id"]] = e["version"]
    deadline = time.monotonic() + timeout

    def held(a: str, v: int) -> float | None:
        """When the companion first held version v or a newer one (a later replan may supersede)."""
        times = [t for ver, t in comps[a].received_at.items() if ver >= v]
        return min(times) if times else None

    while True:
        got = {a: held(a, v) for a, v in latest.items() if a in comps}
        if all(t is not None for t in got.values()):
            break
        if time.monotonic() > deadline:
            print(f"warning: queues never held within {timeout} s: {latest}", file=sys.stderr)
            return None
        await asyncio.sleep(0.01)
    return max(got.values()) - t0  # type: ignore[type-var]


async def run_fleet(n: int, port_offset: int, samples: dict[str, int], tmp: Path,
                    policy: str = "default") -> dict[str, Any]:
    world = load_world()
    fleet = with_port_offset(load_fleet(world=world), port_offset) if n == 5 else synthetic_fleet(world, n, port_offset)
    fleet_file = tmp / f"fleet-{n}.yaml"
    fleet_file.write_text(yaml.safe_dump(fleet_to_dict(fleet)))
    planner_file = tmp / "planner.yaml"
    # A short beacon time-out keeps the kill samples quick; the time-out is not measured.
    planner_file.write_text(yaml.safe_dump({"timing": {"beacon_timeout": 3.0}}))
    key_file = tmp / f"key-{n}"
    if not key_file.exists():
        generate_key(key_file)
    key = load_key(key_file)
    gcs = GcsProcess(tmp, fleet.gcs_port, key_file=key_file, speedup=1.0, policy=policy,
                     db=tmp / f"gcs-{n}.db", planner_config=planner_file,
                     extra=["--fleet", str(fleet_file), "--quiet"]).start()
    comps: dict[str, ScriptedCompanion] = {}
    out: dict[str, list[float]] = {"new_task": [], "battery_false": [], "battery_true": [], "agent_lost": []}
    try:
        await gcs.wait_event("listening", timeout=30)
        async with GcsClient("127.0.0.1", fleet.gcs_port, key=key, timeout=10) as client:
            # A standing workload: one monitoring task per 5 agents keeps every agent busy.
            for k in range(max(1, n // 5)):
                r = await client.add_task({"id": f"mon_{k}", "type": "monitor", "human": "human_target_1",
                                           "distance": 2.0 + k, "number": 4})
                assert r.ok, r.reason
            for v in fleet.vehicles:
                comps[v.id] = await ScriptedCompanion(v, fleet.gcs_port, key, 1.0).start()
            await gcs.wait_event("plan", lambda e: len(e["queues"]) == n, timeout=30)
            await settle(gcs, 0, quiet=1.0, timeout=30)

            # New task (an inspection, then its cancellation restores the plan).
            for i in range(samples["new_task"]):
                mark = gcs.mark()
                t0 = time.time()
                r = await client.add_task({"id": f"ins_{i}", "type": "inspect",
                                           "waypoints": [[(i % 7) * 3.0, 5.0, 3.0]]})
                assert r.ok, r.reason
                lat = await held_after(gcs, comps, mark, t0)
                if lat is not None:
                    out["new_task"].append(lat)
                mark = gcs.mark()
                await client.cancel_task(f"ins_{i}")
                await held_after(gcs, comps, mark, time.time())

            # Battery-enough false, then true again, on a busy agent.
            ids = list(comps)
            # Busy agents only: an idle agent's battery or death changes no plan (nothing sent).
            busy = [a for a in ids if comps[a].queue] or ids
            for i in range(samples["battery"]):
                c = comps[busy[i % len(busy)]]
                for enough, key_name in ((False, "battery_false"), (True, "battery_true")):
                    mark = gcs.mark()
                    t0 = time.time()
                    await c.battery(enough) if enough else await _battery_false(c)
                    lat = await held_after(gcs, comps, mark, t0)
                    if lat is not None:
                        out[key_name].append(lat)

            # Agent killed: latency from the GCS's loss detection.
            for i in range(samples["kill"]):
                busy = [a for a in ids if comps[a].queue] or ids
                aid = busy[(i * 3 + 1) % len(busy)]
                mark = gcs.mark()
                await comps[aid].stop()
                lost = await gcs.wait_event("agent_lost", lambda e, aid=aid: e["id"] == aid, after=mark, timeout=20)
                lat = await held_after(gcs, comps, mark, lost["wall"])
                if lat is not None:
                    out["agent_lost"].append(lat)
                mark = gcs.mark()
                comps[aid] = await ScriptedCompanion(fleet.by_id(aid), fleet.gcs_port, key, 1.0).start()
                await gcs.wait_event("agent_connected", lambda e, aid=aid: e["id"] == aid, after=mark, timeout=20)
                await held_after(gcs, comps, mark, time.time())
    finally:
        for c in comps.values():
            await c.stop()
        gcs.stop()
    plan_ms = [e["ms"] / 1000 for e in gcs.events() if e["event"] == "plan" and "ms" in e]
    out["planner_only"] = plan_ms  # time inside the replan (snapshot + planner + diff), for reference
    return {k: {"n": len(v), "median_ms": round(statistics.median(v) * 1000, 1) if v else None,
                "p99_ms": round(percentile(v, 99) * 1000, 1) if v else None} for k, v in out.items()}


async def _battery_false(c: ScriptedCompanion) -> None:
    """Like the companion's emergency protocol, but without the halt report: the measured path
    is the battery-enough message alone."""
    assert c.ep is not None
    from acw.link import codec
    from acw.link.endpoint import GCS_COMPID, GCS_SYSID

    c.battery_enough = False
    await c.ep.send_acked(codec.make("ACW_BATTERY_ENOUGH", target_system=GCS_SYSID, target_component=GCS_COMPID,
                                     enough=0, remaining=0.2, required=0.5))


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m benchmarks.bench_gcs", description=__doc__.splitlines()[0])
    p.add_argument("--agents", type=int, nargs="+", default=[5, 50])
    p.add_argument("--port-offset", type=int, default=7300)
    p.add_argument("--quick", action="store_true", help="few samples (a smoke run)")
    p.add_argument("--policy", choices=("default", "thesis"), default="default")
    p.add_argument("--json", action="store_true")
    args = p.parse_args(argv)
    results = {}
    load_before = load_average()
    with tempfile.TemporaryDirectory(prefix="bench-gcs-") as tmp:
        for n in args.agents:
            s = ({"new_task": 5, "battery": 3, "kill": 2} if args.quick else
                 {"new_task": 60 if n <= 5 else 30, "battery": 20 if n <= 5 else 10, "kill": 8 if n <= 5 else 5})
            results[n] = asyncio.run(run_fleet(n, args.port_offset + 100 * (n % 50), s, Path(tmp), args.policy))
    meta = {"date": utc_date(), "machine": machine(load_before), "cpu": cpu_model(),
            "python": platform.python_version(), "command": command("benchmarks.bench_gcs", argv),
            "load_before": load_before}
    if args.json:
        print(json.dumps({"meta": meta, "results": results}, indent=2))
        return 0
    print(f"# GCS reaction latency, policy {args.policy} ({meta['date']})")
    print(f"# machine: {meta['machine']}")
    print(f"# command: {meta['command']}")
    print(f"{'agents':>6} {'event':<14} {'n':>4} {'median ms':>10} {'p99 ms':>8} {'target':>7}")
    for n, r in results.items():
        target = 100 if n <= 5 else 500
        for k, v in r.items():
            print(f"{n:>6} {k:<14} {v['n']:>4} {v['median_ms']!s:>10} {v['p99_ms']!s:>8} {target:>7}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
