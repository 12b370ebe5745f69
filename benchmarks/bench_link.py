"""Link-layer benchmark: `python -m benchmarks.bench_link`.

1. Latency of a 10-task queue transfer on loopback, GCS → companion, signed, at 1x sim time
   (the default timings a real run uses): 0 % loss (direct) and 30 % loss each way (through
   a LossyRelay socket). Measured from `send_queue` to the companion holding the whole
   queue ("delivered") and to the GCS receiving the ACK ("acknowledged").
2. Frames per second one endpoint sustains on one core:
   - receive path in-process (parse, signature check, peer update, dispatch), per CPU second;
   - over UDP from a sender in another process at paced rates: the share accepted and the
     share of one core the receiving endpoint used;
   - send path (pack, sign, sendto).

Results are printed and written to docs/bench/link.md (unless --no-write).
"""

from __future__ import annotations

import argparse
import asyncio
import random
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

from acw.dialect import mavlink
from acw.link import COMPANION_COMPID, GCS_COMPID, GCS_SYSID, Endpoint, ListTransfers, codec
from acw.link.lossy import LossyRelay
from acw.link.signing import Signer
from acw.simclock import SimClock
from acw.tasks import Assignment, Task, TaskType
from benchmarks.common import command, header, load_average, percentile, write_results

LOCAL = ("127.0.0.1", 0)
OUT = Path(__file__).resolve().parent.parent / "docs" / "bench" / "link.md"


def ten_tasks(seed: int = 0) -> list[Assignment]:
    """A realistic 10-entry queue: inspections with 5-25 waypoints, monitorings, deliveries."""
    rng = random.Random(seed)
    out = []
    for i in range(10):
        if i % 3 == 0:
            wps = tuple((rng.uniform(0, 80), rng.uniform(0, 80), rng.uniform(5, 25)) for _ in range(rng.randint(5, 25)))
            out.append(Assignment(Task(f"task_{i}", TaskType.INSPECT, waypoints=wps), agents=("uav_1", "uav_2"),
                                  waypoints=wps[::2]))
        elif i % 3 == 1:
            out.append(Assignment(Task(f"task_{i}", TaskType.MONITOR, human="human_target_1", distance=2.0, number=3),
                                  agents=("uav_1", "uav_2", "uav_3"), formation="triangle", slot=1))
        else:
            out.append(Assignment(Task(f"task_{i}", TaskType.DELIVER, tool="hammer", human="human_target_2")))
    return out


async def queue_latency(loss: float, reps: int, key: bytes, speedup: float) -> dict[str, object]:
    clock = SimClock(speedup)
    gcs = await Endpoint.server(LOCAL, sysid=GCS_SYSID, compid=GCS_COMPID, signing_key=key, clock=clock)
    relay = None
    target = gcs.local_address
    if loss:
        relay = LossyRelay(target, loss, loss, seed=42)
        target = await relay.start()
    agent = await Endpoint.client(target, bind=LOCAL, sysid=1, compid=COMPANION_COMPID, signing_key=key, clock=clock)
    # Beacons both ways, as in a real run: they keep each side's view of the other alive.
    gcs.every(1.0, lambda: gcs.broadcast(codec.make("ACW_PLANNER_BEACON")))
    agent.every(1.0, lambda: agent.send(codec.make("ACW_AGENT_BEACON", agent_id="uav_1")))
    while (1, COMPANION_COMPID) not in gcs.peers:
        await gcs.wait_for("ACW_AGENT_BEACON", timeout=10)
    g, a = ListTransfers(gcs), ListTransfers(agent)
    arrived: dict[int, float] = {}
    a.on_queue(lambda peer, version, entries: arrived.__setitem__(version, time.perf_counter()))
    entries = ten_tasks()
    items = len(codec.entries_to_items(entries))
    delivered, acked, failures = [], [], 0
    for v in range(1, reps + 1):
        t0 = time.perf_counter()
        try:
            await g.send_queue((1, COMPANION_COMPID), v, entries)
        except Exception:  # noqa: BLE001 - counted, reported
            failures += 1
            continue
        t1 = time.perf_counter()
        acked.append(t1 - t0)
        delivered.append(arrived.get(v, t1) - t0)
    await agent.close()
    await gcs.close()
    if relay:
        relay.close()
    return {"loss": loss, "reps": reps, "items": items, "failures": failures,
            "delivered_median": statistics.median(delivered), "delivered_p99": percentile(delivered, 99),
            "acked_median": statistics.median(acked), "acked_p99": percentile(acked, 99),
            "retries": gcs.stats.retries + agent.stats.retries}


def signed_frames(key: bytes | None, n: int, sysid: int = 1) -> list[bytes]:
    """n distinct frames (fresh signing timestamps), a mix of beacons and waypoint items."""
    tx = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=COMPANION_COMPID)
    signer = Signer(key) if key else None
    if signer:
        signer.setup(tx, 0)
    beacon = codec.make("ACW_AGENT_BEACON", agent_id="uav_1", acw_type=1, queue_version=7, tool="hammer")
    wps = codec.make("ACW_LIST_WAYPOINTS", target_system=GCS_SYSID, version=1, n=10, xyz=[float(i) for i in range(30)])
    out = []
    for i in range(n):
        if signer:
            signer.stamp(tx)
        out.append(bytes((beacon if i % 2 else wps).pack(tx)))
        tx.seq = (tx.seq + 1) % 256
    return out


async def receive_path(key: bytes | None, n: int) -> float:
    """Frames per CPU second through Endpoint._receive (no socket)."""
    ep = await Endpoint.server(LOCAL, sysid=GCS_SYSID, compid=GCS_COMPID, signing_key=key)
    ep.subscribe("ACW_AGENT_BEACON", lambda m: None)
    frames = signed_frames(key, n)
    addr = ("127.0.0.1", 40000)
    t0 = time.process_time()
    for f in frames:
        ep._receive(f, addr)
    dt = time.process_time() - t0
    assert ep.stats.frames_in == n, ep.stats
    await ep.close()
    return n / dt


async def send_path(key: bytes | None, n: int) -> float:
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(LOCAL)
    sink.setblocking(False)
    ep = await Endpoint.client(sink.getsockname(), bind=LOCAL, sysid=1, compid=COMPANION_COMPID, signing_key=key)
    msg = codec.make("ACW_AGENT_BEACON", agent_id="uav_1", acw_type=1, queue_version=7)
    t0 = time.process_time()
    for i in range(n):
        ep.send(msg)
        if i % 64 == 0:  # drain the sink so the kernel does not drop
            try:
                while True:
                    sink.recv(4096)
            except BlockingIOError:
                pass
            await asyncio.sleep(0)
    dt = time.process_time() - t0
    await ep.close()
    sink.close()
    return n / dt


async def udp_paced(key: bytes | None, rate: int, seconds: float = 2.0) -> dict[str, float]:
    """A sender in another process sends `rate` frames per second for `seconds`; how many the
    endpoint accepts, and how much of its core it used."""
    ep = await Endpoint.server(LOCAL, sysid=GCS_SYSID, compid=GCS_COMPID, signing_key=key)
    n = int(rate * seconds)
    cmd = [sys.executable, "-m", "benchmarks.bench_link", "--blast", str(ep.local_address[1]), str(n), str(rate),
           key.hex() if key else "-"]
    proc = await asyncio.create_subprocess_exec(*cmd, stdout=subprocess.PIPE)
    line = await proc.stdout.readline()  # "ready": frames prepared, about to send
    assert line.strip() == b"ready", line
    c0, w0 = time.process_time(), time.perf_counter()
    await proc.wait()
    last = -1
    while ep.stats.datagrams_in != last:  # let the socket drain what is queued
        last = ep.stats.datagrams_in
        await asyncio.sleep(0.05)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    got = ep.stats.frames_in
    await ep.close()
    return {"rate": rate, "sent": n, "accepted": got, "cpu_share": cpu / wall}


def blast(port: int, n: int, rate: int, key_hex: str) -> None:
    """(in the sender process) n frames at `rate` per second, in chunks of 50."""
    key = None if key_hex == "-" else bytes.fromhex(key_hex)
    frames = signed_frames(key, n, sysid=2)
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    print("ready", flush=True)
    t0 = time.perf_counter()
    for i in range(0, n, 50):
        for f in frames[i:i + 50]:
            try:
                s.sendto(f, ("127.0.0.1", port))
            except OSError:
                pass
        ahead = t0 + (i + 50) / rate - time.perf_counter()
        if ahead > 0:
            time.sleep(ahead)


async def run(args: argparse.Namespace) -> str:
    key = bytes(random.Random(1).randrange(256) for _ in range(32))
    load0 = load_average()
    lat = [await queue_latency(0.0, args.reps, key, args.speedup),
           await queue_latency(0.3, args.lossy_reps, key, args.speedup)]
    recv = {name: await receive_path(k, args.frames) for name, k in (("signed", key), ("insecure", None))}
    send = {name: await send_path(k, args.frames) for name, k in (("signed", key), ("insecure", None))}
    paced = {name: [await udp_paced(k, r) for r in args.rates] for name, k in (("signed", key), ("insecure", None))}
    ms = lambda s: f"{s * 1000:.1f} ms"  # noqa: E731
    lines = [
        *header("Link-layer benchmark", command("benchmarks.bench_link"), load_before=load0,
                machine_note=" (the machine was shared with other jobs: the UDP rows measure contention as much "
                "as the endpoint)",
                notes=[f"pymavlink {__import__('pymavlink').__version__}, MAVLink 2, signing on unless said"]),
        "## 10-task queue transfer, GCS → companion, loopback",
        "",
        f"Default timings (retry at most 0.25 s, adapted to the measured round trip, floor 10 ms; back-off ×2 "
        f"after 3 tries, to 1 s; window 32) at {args.speedup:g}x sim time; "
        f"the queue is {lat[0]['items']} list items. 30 % loss is applied to each direction by a "
        "relay socket, with seeded randomness.",
        "",
        "| loss each way | transfers | failed | delivered median | delivered p99 | acknowledged median | acknowledged p99 | retries |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in lat:
        lines.append(f"| {r['loss']:.0%} | {r['reps']} | {r['failures']} | {ms(r['delivered_median'])} | "
                     f"{ms(r['delivered_p99'])} | {ms(r['acked_median'])} | {ms(r['acked_p99'])} | {r['retries']} |")
    lines += [
        "",
        "At 0 % loss a transfer is two round trips (COUNT → REQUEST, then one burst of items → ACK). "
        "With loss, time goes to waiting: on loopback the round trip is well under a millisecond, so "
        "a lost COUNT, REQUEST or ACK costs one 10 ms floor interval and a partly lost burst 5 ms; "
        "the p99 is several losses in a row, the later ones backed off.",
        "",
        "## Frames per second on one core",
        "",
        f"{args.frames} frames each (half ACW_AGENT_BEACON, half 253-byte ACW_LIST_WAYPOINTS).",
        "",
        "| path | signed | insecure |",
        "|---|---|---|",
        f"| receive, in-process (parse + verify + dispatch), per CPU s | {recv['signed']:,.0f} | {recv['insecure']:,.0f} |",
        f"| send (pack + sign + sendto), per CPU s | {send['signed']:,.0f} | {send['insecure']:,.0f} |",
        "",
        "Over UDP, from a sender process pacing its frames (2 s at each rate): frames accepted "
        "and the share of one core the receiving endpoint used.",
        "",
        "| offered frames/s | signed: accepted | signed: core used | insecure: accepted | insecure: core used |",
        "|---|---|---|---|---|",
        *[f"| {a['rate']:,} | {a['accepted'] / a['sent']:.1%} | {a['cpu_share']:.0%} | "
          f"{b['accepted'] / b['sent']:.1%} | {b['cpu_share']:.0%} |" for a, b in zip(paced["signed"], paced["insecure"])],
        "",
        "The in-process row is the endpoint's own cost (about 15-20 µs a frame signed); over UDP, "
        "frames are lost when the receiving process does not get the CPU for long enough to "
        "drain its 1 MB socket buffer. For scale: a fleet of 20 vehicles at the stub's default "
        "streams sends the GCS a few hundred frames per second, beacons and feedback included.",
        "",
    ]
    return "\n".join(lines)


def main() -> None:
    if len(sys.argv) > 1 and sys.argv[1] == "--blast":
        blast(int(sys.argv[2]), int(sys.argv[3]), int(sys.argv[4]), sys.argv[5])
        return
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--reps", type=int, default=200, help="transfers at 0 %% loss (default %(default)s)")
    p.add_argument("--lossy-reps", type=int, default=100, help="transfers at 30 %% loss (default %(default)s)")
    p.add_argument("--speedup", type=float, default=1.0, help="sim-time speedup of the timings (default 1)")
    p.add_argument("--frames", type=int, default=20000, help="frames per throughput measurement")
    p.add_argument("--rates", type=lambda t: [int(x) for x in t.split(",")], default=[5000, 10000, 20000, 40000],
                   help="offered rates for the UDP test, frames/s (default 5000,10000,20000,40000)")
    p.add_argument("--no-write", action="store_true", help=f"print only, do not write {OUT}")
    args = p.parse_args()
    report = asyncio.run(run(args))
    print(report)
    if not args.no_write:
        write_results(OUT, report)


if __name__ == "__main__":
    main()
