#!/usr/bin/env python3
"""Per-call latency of the generated momentum observer `<robot>_observer_step` and its ratio to the
`<robot>_fnd` call, both timed in C in the same run (benchmarks/observer_harness.c, calls alternating).

For each robot this builds the controller (or reuses a current build under --build-root), compiles the
harness with the build's C (the timed files `<robot>.c`, `<robot>_fnd.c`, `<robot>_observer*.c` at
gcc -std=c99 -O3 as benchmarks/latency.py, the rest at -O0), draws random states within the joint limits
(`latency.random_states`) and runs the harness pinned to one core. Goal: observer <= 0.5x fnd.

    python benchmarks/observer_latency.py [--robots lwr7 upper17] [--calls 100000] [--states 1000]
                                          [--build-root DIR]
Prints a Markdown table on stdout; progress on stderr.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import latency  # noqa: E402  (benchmarks/latency.py: builds, harness compile, states, pinning, CPU model)
from reference import Reference  # noqa: E402  (tests/ is on the path through latency)

HARNESS = HERE / "observer_harness.c"
ROBOTS = ("lwr7", "upper17")
TIMED = ("{robot}_observer.c", "{robot}_observer_kernels.c")
DEFINES = ("-DOBSERVER_INIT={robot}_observer_init", "-DOBSERVER_STEP={robot}_observer_step",
           "-DOBSERVER_STATE={ROBOT}_observer_state")


def say(msg: str) -> None:
    print(f"observer_latency: {msg}", file=sys.stderr, flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=list(ROBOTS), metavar="ROBOT")
    ap.add_argument("--calls", type=int, default=100_000, help="timed calls of each function (default 1e5)")
    ap.add_argument("--states", type=int, default=1000, help="random states the calls cycle through")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--build-root", type=Path, help="folder holding (or receiving) <robot>/ builds")
    args = ap.parse_args(argv)

    rows = []
    with tempfile.TemporaryDirectory(prefix="fndgen-observer-latency-") as scratch:
        scratch = Path(scratch)
        exes = {}
        for r in args.robots:
            folder = latency.build_dir(r, args.build_root, scratch)
            exes[r] = scratch / f"observer_harness_{r}"
            say(f"{r}: compiling the harness ({' '.join(latency.CFLAGS)})")
            latency.compile_harness(folder, exes[r], harness=HARNESS, timed_extra=TIMED, defines=DEFINES)
            latency.random_states(Reference(*latency.robot_files(r)), args.states, args.seed).tofile(
                scratch / f"states_{r}.bin")
        pinned = latency.pin_to_one_core()
        say(pinned)
        for r in args.robots:
            say(f"{r}: {args.calls} calls each")
            out = subprocess.run([str(exes[r]), str(args.calls), str(scratch / f"states_{r}.bin")],
                                 check=True, capture_output=True, text=True).stdout.split()
            rows.append((r, *map(float, out[:4])))

    print(f"<!-- {latency.cpu_model()}; {pinned}; timed files: gcc {' '.join(latency.CFLAGS)}; "
          f"{args.states} random states within limits; {args.calls} calls each, alternating -->")
    print()
    print("| robot | observer_step median µs | p99 µs | fnd median µs | p99 µs | observer / fnd |")
    print("|---|---:|---:|---:|---:|---:|")
    for r, o_med, o_p99, f_med, f_p99 in rows:
        print(f"| {r} | {latency.fmt(o_med)} | {latency.fmt(o_p99)} | {latency.fmt(f_med)} | {latency.fmt(f_p99)} "
              f"| {o_med / f_med:.2f}× |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
