"""What PX4's own stream rates cost the stub: `python -m benchmarks.bench_stub_rates`.

The stub streams a light set by default (enough for acw) and, with `--rates px4`, what a
current PX4 sends on its onboard (API) link: ~440 frames/s per vehicle instead of ~22. This
measures the stub's CPU per vehicle for both sets, idle on the ground and flying, at real
time, with the far end of bench_stub draining every port. Results: docs/bench/stub_rates.md.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from benchmarks.bench_stub import run_trial
from benchmarks.common import command, header, load_average, write_results

OUT = Path(__file__).resolve().parent.parent / "docs" / "bench" / "stub_rates.md"

HEAD = ("| rate set | vehicles | flying | CPU (of one core) | CPU per vehicle | frames sent/s per vehicle | keeps up |\n"
        "|---|---|---|---|---|---|---|")


def _row(r: dict) -> str:
    return (f"| {r['rates']} | {r['n']} | {'yes' if r['fly'] else 'no'} | {r['cpu_share'] * 100:.0f}% "
            f"| {r['cpu_share'] * 100 / r['n']:.2f}% | {r['tx_frames'] / r['wall'] / r['n']:.0f} "
            f"| {'yes' if r['ok'] else 'no'} |")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vehicles", type=int, default=20, help="vehicles per trial (default: %(default)s)")
    ap.add_argument("--seconds", type=float, default=10.0, help="wall seconds measured per trial (default: %(default)s)")
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args()

    from acw.link.keys import generate_key

    key_path = str(generate_key(Path(tempfile.mkdtemp(prefix="bench_stub_rates_")) / "signing.key"))
    load = load_average()
    rows = []
    print(HEAD)
    for rates in ("light", "px4"):
        for fly in (False, True):
            r = run_trial(args.vehicles, 1.0, args.seconds, key_path, pin=False, fly=fly, rates=rates)
            rows.append(r)
            print(_row(r), flush=True)
    if not args.no_write:
        argv = [f"--vehicles={args.vehicles}", f"--seconds={args.seconds:g}"]
        lines = header("SITL stub: the cost of PX4's stream rates", command("benchmarks.bench_stub_rates", argv),
                       load_before=load, notes=[
                           "`light`: the default streams (about 22 frames/s per link); `px4`: the API link streams as "
                           "current PX4's onboard link (ATTITUDE 100 Hz, GLOBAL_POSITION_INT and HIGHRES_IMU 50 Hz, "
                           "LOCAL_POSITION_NED and ODOMETRY 30 Hz …), the GCS link stays light",
                           "real time (1x); \"keeps up\" as in stub.md (sim time within 1 % of wall, heartbeats delivered, "
                           "no handler errors)",
                       ])
        write_results(OUT, [*lines, HEAD, *(_row(r) for r in rows), ""])
    return 0


if __name__ == "__main__":
    sys.exit(main())
