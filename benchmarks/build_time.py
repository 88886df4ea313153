#!/usr/bin/env python3
"""Wall time of `fndgen.build` per robot, split into generating the C and compiling it.

"generate" is `fndgen.pipeline.build(..., compile=False)`: URDF/tasks parsing, the symbolic
dynamics from the (cached) Pinocchio-on-CasADi bridge, the task-space laws and the C code
generation; "compile" is `fndgen.codegen.controller.library(...).build` on the result (gcc, one process per
source file, in parallel). With --cold, it first times a cold compile of the bridge itself in a
subprocess whose FNDGEN_CACHE_DIR is a fresh temporary folder (several minutes); the user's
cache is not touched. Besides the shipped robots it times the suite of real robots of
robots/suite.yaml (URDFs from the example-robot-data package); a robot the installed fndgen
cannot take yet is listed with the reason. `--optimisation -O0` compiles as the tests do.
Prints a Markdown table on stdout; progress goes to stderr.

    python benchmarks/build_time.py [--robots planar6 lwr7 upper17 panda ...] [--cold] [--optimisation -O0]
"""

from __future__ import annotations

import argparse
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(Path(__file__).resolve().parent))

from latency import ROBOTS, robot_files  # noqa: E402  (also puts the repository on sys.path)
from fndgen.model import bridge_build  # noqa: E402
from fndgen import toolchain  # noqa: E402
from fndgen.codegen import controller as codegen  # noqa: E402
from fndgen import pipeline  # noqa: E402
from fndgen.model import robot_data  # noqa: E402
from fndgen.errors import FndgenError  # noqa: E402

COLD_BRIDGE = "from fndgen.model import bridge_build; bridge_build.bridge_executable()"


def say(msg: str) -> None:
    print(f"build_time: {msg}", file=sys.stderr, flush=True)


def time_build(robot: str, scratch: Path, optimisation: str | None = None) -> tuple[float, float]:
    out = scratch / robot
    t0 = time.perf_counter()
    manifest = pipeline.build(*robot_files(robot), out, compile=False, quiet=True)
    t1 = time.perf_counter()
    codegen.library(out, manifest, optimisation).build(out / manifest.library)
    t2 = time.perf_counter()
    return t1 - t0, t2 - t1


def time_cold_bridge() -> float:
    with tempfile.TemporaryDirectory(prefix="fndgen-cold-cache-") as cache:
        env = dict(os.environ, FNDGEN_CACHE_DIR=cache)
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", COLD_BRIDGE], env=env, check=True, cwd=ROOT)
        return time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=[*ROBOTS, *robot_data.suite()], metavar="ROBOT")
    ap.add_argument("--optimisation", metavar="FLAG",
                    help="one optimisation flag for every C file (default: fndgen's per-file choice)")
    ap.add_argument("--cold", action="store_true",
                    help="also time a cold bridge compile (fresh FNDGEN_CACHE_DIR, subprocess, minutes)")
    args = ap.parse_args(argv)

    cold = None
    if args.cold:
        say("compiling the bridge into a fresh cache (several minutes) ...")
        cold = time_cold_bridge()
        say(f"cold bridge compile: {cold:.1f} s")
    say("making sure the bridge is cached ...")
    t0 = time.perf_counter()
    bridge_build.bridge_executable()
    warm = time.perf_counter() - t0
    if warm > 5:
        say(f"the bridge was not cached; compiled it in {warm:.0f} s (not counted below)")

    rows = []
    with tempfile.TemporaryDirectory(prefix="fndgen-build-time-") as scratch:
        for r in args.robots:
            say(f"{r} ...")
            try:
                gen, comp = time_build(r, Path(scratch), args.optimisation)
            except FndgenError as e:
                say(f"{r}: not built: {e}")
                rows.append((r, None, str(e).split(": ", 1)[-1]))
                continue
            say(f"{r}: generate {gen:.1f} s, compile {comp:.1f} s")
            rows.append((r, gen, comp))

    print(f"<!-- {os.cpu_count()} logical CPUs; Python {platform.python_version()}; "
          f"C flags {' '.join(toolchain.C_FLAGS)} {args.optimisation or '(-O1, -O0 for large files)'}; "
          "bridge cached -->")
    print()
    print("| robot | build s (generate) | compile s |")
    print("|---|---:|---:|")
    for r, gen, comp in rows:
        print(f"| {r} | {gen:.1f} | {comp:.1f} |" if gen is not None else f"| {r} | not built: {comp} | |")
    if cold is not None:
        print()
        print(f"Cold bridge compile (fresh FNDGEN_CACHE_DIR, once per environment): {cold:.0f} s.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
