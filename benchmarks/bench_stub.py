"""SITL stub benchmark: `python -m benchmarks.bench_stub`.

1. Scale at real time: how many vehicles one stub process keeps at 1x on one core, with
   the default streams on both links (GCS link signed), and the CPU share per vehicle.
   Idle on their pads, and all flying.
2. Speed-up: the highest --speedup at which 5 vehicles (in the air) keep sim time within
   1 % of K x wall time.

Each trial runs the stub in a child process (`--trial`; single-threaded asyncio, so it uses
at most one core; `--pin` pins it to CPU 0); this process is the other end of every link: it
drains all the GCS and API ports and counts the heartbeats. "Keeps up" means sim time stayed
within 1 % of K x wall (in 90 % of 50 ms samples) and the streams
really arrived (>= 99 % of the heartbeats due in the window). Ports lie above 61000, outside
the ephemeral range and the ranges tests allocate.

Results are printed and written to docs/bench/stub.md (unless --no-write).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import selectors
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from benchmarks.common import command, header, write_results

OUT = Path(__file__).resolve().parent.parent / "docs" / "bench" / "stub.md"
# Ports above Linux's ephemeral range (32768-60999, where other processes' client sockets
# land) and above every test's range: GCS 61010, stub binds 61040+i and 65030+i, API 62000+i.
PORT_OFFSET = 46460
API_BASE = 62000
MAX_VEHICLES = 249  # MAVLink sysids are one byte; acw's tools and GCS use 250..255


def bench_fleet(n: int):
    from dataclasses import replace

    from acw.config import load_world, synthetic_fleet

    if n > MAX_VEHICLES:
        raise SystemExit(f"at most {MAX_VEHICLES} vehicles fit the benchmark's port range")
    fleet = synthetic_fleet(load_world(), n, PORT_OFFSET)
    return replace(fleet, vehicles=tuple(replace(v, api_port=API_BASE + v.instance) for v in fleet.vehicles))
WARMUP = 1.5  # wall seconds before measuring


# ---------------------------------------------------------------------------- child: the stub


def _runqueue_wait() -> float:
    """Seconds this process spent runnable but waiting for a CPU (Linux schedstat), or NaN."""
    try:
        return int(Path("/proc/self/schedstat").read_text().split()[1]) / 1e9
    except (OSError, IndexError, ValueError):
        return float("nan")


def _pin(cpu: int) -> None:
    try:
        os.sched_setaffinity(0, {cpu % os.cpu_count()})
    except (AttributeError, OSError):
        pass


async def _fly_all(stub) -> None:
    """Take every vehicle off and send it on a long straight leg (so all move while measured)."""
    # Past PX4's boot-time checks first: arming is refused until then (docs/stub.md).
    await stub.wait_until(lambda: all(v.ready() for v in stub.vehicles), 120)
    for v in stub.vehicles:
        v.params.set("COM_DISARM_PRFLT", -1)
        v.arm(stub.sim_time)
        v.takeoff(5.0)
    await stub.wait_until(lambda: all(v.in_air and v.mode.name == "HOLD" for v in stub.vehicles), 60)
    for i, v in enumerate(stub.vehicles):
        v.reposition((v.pos[0] + (40 if i % 2 else -40), v.pos[1] + 10, 6.0), None)


async def _trial(n: int, speedup: float, seconds: float, key_path: str, fly: bool = False, rates: str = "light") -> dict:
    from acw.config import load_world
    from sitl_stub.server import Stub, StubConfig

    world = load_world()
    fleet = bench_fleet(n)
    key = Path(key_path).read_bytes()
    async with Stub(StubConfig(world, fleet, key=key, speedup=speedup, bind_host="127.0.0.1", rates=rates)) as stub:
        def sent() -> int:
            return sum(link.stats.tx_frames for ap in stub.autopilots for link in ap.links.values())

        if fly:
            await _fly_all(stub)
        await asyncio.sleep(WARMUP)
        print("measure", flush=True)  # the far end counts heartbeats between these two lines
        s0, w0, c0, tx0, q0 = stub.sim_time, time.monotonic(), time.process_time(), sent(), _runqueue_wait()
        max_lag = 0.0
        ratios = []  # sim time / (K x wall) since the start, sampled every 50 ms
        end = w0 + seconds
        while time.monotonic() < end:
            await asyncio.sleep(0.05)
            max_lag = max(max_lag, stub.lag)
            ratios.append(stub.sim_time / stub.clock.now())
        s1, w1, c1, q1 = stub.sim_time, time.monotonic(), time.process_time(), _runqueue_wait()
        print("stop", flush=True)
        tx = sent() - tx0
        errors = sum(link.stats.errors for ap in stub.autopilots for link in ap.links.values())
        ratios.sort()
        moving = sum(1 for v in stub.vehicles if abs(v.vel[0]) > 0.1)
    return {"n": n, "speedup": speedup, "fly": fly, "rates": rates, "moving": moving, "sim": s1 - s0, "wall": w1 - w0, "cpu": c1 - c0, "max_lag": max_lag,
            "tx_frames": tx, "errors": errors, "waited": q1 - q0,
            "ratio_p10": ratios[len(ratios) // 10], "ratio_min": ratios[0]}


# ---------------------------------------------------------------------------- parent: the far end


def _sinks(n: int) -> list[socket.socket]:
    fleet = bench_fleet(n)
    ports = [fleet.gcs_port] + [v.api_port for v in fleet.vehicles]
    socks = []
    for p in ports:
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        s.bind(("127.0.0.1", p))
        s.setblocking(False)
        socks.append(s)
    return socks


def _count_heartbeats(data: bytes) -> int:
    """HEARTBEATs in a datagram of MAVLink 2 frames (the stub packs several per datagram)."""
    n = i = 0
    while i + 10 <= len(data) and data[i] == 0xFD:
        if data[i + 7] == 0 and data[i + 8] == 0 and data[i + 9] == 0:
            n += 1
        i += 12 + data[i + 1] + (13 if data[i + 2] & 1 else 0)
    return n


def run_trial(n: int, speedup: float, seconds: float, key_path: str, pin: bool, fly: bool = False,
              rates: str = "light") -> dict:
    socks = _sinks(n)
    sel = selectors.DefaultSelector()
    for s in socks:
        sel.register(s, selectors.EVENT_READ)
    cmd = [sys.executable, "-m", "benchmarks.bench_stub", "--trial", str(n), "--speedup", str(speedup),
           "--seconds", str(seconds), "--key", key_path] + (["--pin"] if pin else []) + (["--fly"] if fly else []) + ["--rates", rates]
    child = subprocess.Popen(cmd, stdout=subprocess.PIPE)
    assert child.stdout is not None
    os.set_blocking(child.stdout.fileno(), False)
    sel.register(child.stdout, selectors.EVENT_READ)
    heartbeats = 0
    counting = False
    out = b""
    try:
        while True:
            for key, _ in sel.select(0.2):
                f = key.fileobj
                if f is child.stdout:
                    chunk = child.stdout.read() or b""
                    out += chunk
                    counting = b"measure" in out and b"stop" not in out
                    if not chunk and child.poll() is not None:
                        raise StopIteration
                    continue
                while True:
                    try:
                        data = f.recv(65536)
                    except BlockingIOError:
                        break
                    if counting:
                        heartbeats += _count_heartbeats(data)
            if child.poll() is not None and b"}" in out:
                break
    except StopIteration:
        pass
    finally:
        child.wait()
        for s in socks:
            s.close()
    res = json.loads(out.decode().strip().splitlines()[-1])
    res["heartbeats"] = heartbeats
    res["heartbeats_due"] = 2 * n * res["sim"]  # 1 Hz of sim time on two links
    res["ratio"] = res["ratio_p10"]
    res["cpu_share"] = res["cpu"] / res["wall"]
    res["wait_share"] = res["waited"] / res["wall"]
    res["delivered"] = heartbeats / res["heartbeats_due"] if res["heartbeats_due"] else 0.0
    res["ok"] = res["ratio"] >= 0.99 and res["delivered"] >= 0.99 and res["errors"] == 0
    return res


HEAD = ("| vehicles | speedup | sim/(K·wall), 10th pct | worst | max lag (sim) | CPU (of one core) | CPU per vehicle | waited for a CPU "
        "| frames sent/s | heartbeats arrived | keeps up |\n|---|---|---|---|---|---|---|---|---|---|---|")


def _fmt(r: dict) -> str:
    return (f"| {r['n']} | {r['speedup']:g} | {r['ratio'] * 100:.1f}% | {r['ratio_min'] * 100:.1f}% | {r['max_lag']:.2f} s | {r['cpu_share'] * 100:.0f}% "
            f"| {r['cpu_share'] * 100 / r['n']:.2f}% | {r['wait_share'] * 100:.0f}% | {r['tx_frames'] / r['wall'] / 1000:.1f}k | "
            f"{r['delivered'] * 100:.1f}% | {'yes' if r['ok'] else 'no'} |")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trial", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--speedup", type=float, default=1.0, help=argparse.SUPPRESS)
    ap.add_argument("--seconds", type=float, default=10.0, help="wall seconds measured per trial (default: %(default)s)")
    ap.add_argument("--key", help=argparse.SUPPRESS)
    ap.add_argument("--vehicles", default="50,100,150,200,249", help="vehicle counts at 1x (default: %(default)s)")
    ap.add_argument("--speedups", default="10,20,40,80,120,160,240,320", help="speed-ups with 5 flying vehicles (default: %(default)s)")
    ap.add_argument("--no-write", action="store_true", help="print only")
    ap.add_argument("--fly", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--rates", default="light", help=argparse.SUPPRESS)
    ap.add_argument("--flying", default="100,150,200,249", help="vehicle counts at 1x, all flying (default: %(default)s)")
    ap.add_argument("--pin", action="store_true", help="pin the stub process to CPU 0 (default: the OS picks one core)")
    args = ap.parse_args()
    if args.trial:
        if args.pin:
            _pin(0)
        print(json.dumps(asyncio.run(_trial(args.trial, args.speedup, args.seconds, args.key, args.fly, args.rates))), flush=True)
        return 0

    from acw.link.keys import generate_key

    tmp = tempfile.mkdtemp(prefix="bench_stub_")
    key_path = str(generate_key(Path(tmp) / "signing.key"))
    head = HEAD
    scale = []
    print(head)
    for n in [int(x) for x in args.vehicles.split(",")]:
        r = run_trial(n, 1.0, args.seconds, key_path, args.pin)
        scale.append(r)
        print(_fmt(r), flush=True)
        if not r["ok"]:
            break
    flying = []
    for n in [int(x) for x in args.flying.split(",") if x]:
        r = run_trial(n, 1.0, args.seconds, key_path, args.pin, fly=True)
        flying.append(r)
        print(_fmt(r) + " (flying)", flush=True)
        if not r["ok"]:
            break
    speed = []
    for k in [float(x) for x in args.speedups.split(",")]:
        r = run_trial(5, k, args.seconds, key_path, args.pin, fly=True)
        speed.append(r)
        print(_fmt(r), flush=True)
        if not r["ok"]:
            break
    best_n = max((r["n"] for r in scale if r["ok"]), default=0)
    best_fly = max((r["n"] for r in flying if r["ok"]), default=0)
    best_k = max((r["speedup"] for r in speed if r["ok"]), default=0)
    print(f"\nvehicles at 1x: {best_n}; speed-up with 5 vehicles: {best_k:g}")
    if not args.no_write:
        write(scale, flying, speed, best_n, best_fly, best_k)
    return 0


def _capacity(scale: list[dict]) -> str:
    ok = [r for r in scale if r["ok"]] or scale
    if not ok:
        return ""
    r = max(ok, key=lambda r: r["n"])
    per = r["cpu_share"] / r["n"]
    return (f"; at {r['n']} vehicles that is {per * 100:.2f} % of a core each, so a core of its own would carry "
            f"about {int(1 / per)} vehicles (extrapolated, not measured)") if per > 0 else ""


NOTES = """\
pymavlink {pymavlink}; the stub is one single-threaded process (at most one core); the far end (draining every port, counting heartbeats) is another
streams per vehicle and link (sim Hz): HEARTBEAT, SYS_STATUS, BATTERY_STATUS, EXTENDED_SYS_STATE, GPS_RAW_INT, VFR_HUD 1; GLOBAL_POSITION_INT, LOCAL_POSITION_NED, ATTITUDE 5; HOME_POSITION 0.5; GPS_GLOBAL_ORIGIN 0.1 — about 21.6 frames/s per link, 43 per vehicle; GCS link signed
physics: 50 steps per sim second for vehicles that are armed or in the air, 5 for those sitting disarmed on the ground"""


def write(scale: list[dict], flying: list[dict], speed: list[dict], best_n: int, best_fly: int, best_k: float) -> None:
    import pymavlink

    head = HEAD
    opening = "\n".join(header("SITL stub benchmark", command("benchmarks.bench_stub"),
                               machine_note=" at the end (the machine is shared with other jobs while measured)",
                               notes=NOTES.format(pymavlink=getattr(pymavlink, "__version__", "?")).splitlines()))
    text = f"""{opening}
"sim/(K·wall)" is sim time over K × wall time since the stub started, sampled every 50 ms through the measured window (after a warm-up); "Keeps up" = that ratio was at least 99 % in at least 90 % of the samples (the 10th percentile column), at least 99 % of the heartbeats due in the window arrived at the far end, and no handler errors. "worst" and "max lag" (the largest sim-time backlog seen) show the stalls of the shared machine.

## Vehicles at real time (1x) on one core

{head}
{chr(10).join(_fmt(r) for r in scale)}

**{best_n} vehicles** kept real time (target ≥ 100; 249 is the most one stub simulates at all — MAVLink system ids are one byte and acw uses 250..255 — so the CPU column is the headroom). The CPU share per vehicle is the stub process's CPU time over wall time, divided by the vehicle count{_capacity(scale)}. "waited for a CPU" is the share of wall time the stub was runnable but not running (Linux schedstat run delay): the machine is shared, and when that share is high the stub falls behind for want of a CPU, not for want of speed.

### The same, every vehicle flying

Every vehicle armed, took off to 5 m and flies a 40 m leg at cruise speed during the measured window.

{head}
{chr(10).join(_fmt(r) for r in flying)}

**{best_fly} flying vehicles** kept real time.

## Speed-up with 5 vehicles (in the air)

The 5 vehicles take off and fly a 40 m leg, then hold; all of it counts, in the air the whole window.

{head}
{chr(10).join(_fmt(r) for r in speed)}

**Speed-up {best_k:g}** kept sim time within 1 % of K × wall with 5 vehicles (target ≥ 20).

When the CPU cannot keep up, the stub does at most 50 catch-up steps per wake-up and lets sim time fall behind (reported as `lag`, and "behind by" in the status table) instead of skipping physics.
"""
    write_results(OUT, text)


if __name__ == "__main__":
    sys.exit(main())
