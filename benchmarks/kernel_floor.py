#!/usr/bin/env python3
"""Where the time of the generated `fnd` kernel goes: the quantities it needs from Pinocchio, timed alone.

For each robot this builds, from the same symbolic model as `fndgen build` (`pipeline.prepare`), one
CasADi kernel per piece with the code generator's options (one CSE pass per function):

  M          (q) -> M (crba)
  C·y        (q, dq, Y) -> [C q̇, C Y], Y n x r: the r + 1 Coriolis products the law uses, computed as the
             kernel computes them (Y is a dense input here; in the law the y_i are J⁻¹ columns times ẋ̃_i)
  g          (q) -> g
  J, J̇       (q, dq) -> J, J̇
  J⁻¹        (q) -> J⁻¹ (with J)
  floor      all of the above in one kernel (one CSE pass shares their forward kinematics)
  fnd        the `fnd` kernel itself (law inputs: the state's references, the rest fixed numbers)

compiles each with the tuned flags of latency_pinocchio.py (the CMake flags plus -march=native) into
benchmarks/floor_harness.c and times them pinned to one core on the same random states, interleaved
over --rounds rounds. Prints a Markdown table (instructions, median / p99 µs) on stdout.

    python benchmarks/kernel_floor.py [--robots lwr7 upper17] [--calls 100000] [--rounds 5]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import casadi as ca

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import latency as lat  # noqa: E402  (also puts the repository and tests/ on sys.path)
from latency_pinocchio import run_rounds  # noqa: E402
from fndgen.codegen import controller as codegen  # noqa: E402
from fndgen import pipeline  # noqa: E402
from fndgen.model import spec as spec_mod  # noqa: E402
from fndgen.laws import LawInputs, entry_points  # noqa: E402
from reference import Reference  # noqa: E402

HARNESS = HERE / "floor_harness.c"
PIECES = ("M", "C·y", "g", "J, J̇", "J⁻¹", "floor", "fnd")


def kernels(robot: str) -> dict[str, ca.Function]:
    urdf, tasks = lat.robot_files(robot)
    spec = spec_mod.load(urdf, tasks)
    ts, _ = pipeline.prepare(spec)
    q, dq, n, r = ts.q, ts.dq, spec.dof, len(spec.tasks)
    Y = ca.SX.sym("Y", n, r)
    Cy = ca.mtimes(ts.C, ca.horzcat(dq, Y))
    fnd = next(e for e in entry_points(ts, LawInputs.symbols(n)) if e.name == "fnd")
    pieces = {
        "M": ([q], [ts.M]), "C·y": ([q, dq, Y], [Cy]), "g": ([q], [ts.g]), "J, J̇": ([q, dq], [ts.J, ts.Jdot]),
        "J⁻¹": ([q], [ts.Jinv]), "floor": ([q, dq, Y], [ts.M, Cy, ts.g, ts.J, ts.Jdot, ts.Jinv]),
        "fnd": ([p.expr for p in fnd.inputs], [p.expr for p in fnd.outputs]),
    }
    return {k: ca.Function(f"piece{i}", ins, [ca.densify(o) for o in outs], codegen.FUNCTION_OPTIONS)
            for i, (k, (ins, outs)) in enumerate(pieces.items())}


def compile_piece(f: ca.Function, n: int, folder: Path) -> Path:
    name = f.name()
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        f.generate(f"{name}.c", codegen.CODEGEN_OPTIONS)
    finally:
        os.chdir(cwd)
    exe = folder / f"harness_{name}"
    subprocess.run([os.environ.get("CC", "gcc"), *lat.CFLAGS_TUNED, f"-DKERNEL={name}", f"-DNDOF={n}",
                    "-I", str(folder), "-I", str(HERE), str(HARNESS), str(folder / f"{name}.c"), "-o", str(exe),
                    "-lm"], check=True)
    return exe


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=["lwr7", "upper17"], metavar="ROBOT")
    ap.add_argument("--calls", type=int, default=100_000, help="timed calls per piece, split over the rounds")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--states", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    per_round = str(max(1, args.calls // args.rounds))
    rows = []
    with tempfile.TemporaryDirectory(prefix="fndgen-floor-") as scratch:
        scratch = Path(scratch)
        prepared = {}
        for r in args.robots:
            lat.say(f"{r}: kernels and harnesses")
            folder = scratch / r
            folder.mkdir()
            ref = Reference(*lat.robot_files(r))
            lat.random_states(ref, args.states, args.seed).tofile(folder / "states.bin")
            fs = kernels(r)
            prepared[r] = ({k: compile_piece(f, ref.n, folder) for k, f in fs.items()},
                           {k: f.n_instructions() for k, f in fs.items()}, folder / "states.bin")
        pinned = lat.pin_to_one_core()
        lat.say(pinned)
        for r in args.robots:
            exes, counts, states = prepared[r]
            lat.say(f"{r}: {args.rounds} interleaved rounds of {per_round} calls per piece")
            timed, _ = run_rounds({k: [str(e), per_round, str(states)] for k, e in exes.items()}, args.rounds)
            rows.append((r, counts, timed))
    print(f"<!-- {lat.cpu_model()}; {pinned}; {os.environ.get('CC', 'gcc')} {' '.join(lat.CFLAGS_TUNED)}; "
          f"{args.states} random states; {args.rounds} interleaved rounds of {per_round} calls per piece after "
          f"2000 warm-up (median of round medians, median of round p99s) -->")
    print()
    print("| robot | " + " | ".join(PIECES) + " | fnd − floor |")
    print("|---|" + "---:|" * (len(PIECES) + 1))
    for r, counts, timed in rows:
        cells = [f"{counts[k]:,} / {lat.fmt(timed[k][0])} / {lat.fmt(timed[k][1])}" for k in PIECES]
        gap = f"{counts['fnd'] - counts['floor']:,} / {lat.fmt(timed['fnd'][0] - timed['floor'][0])}"
        print(f"| {r} | " + " | ".join(cells) + f" | {gap} |")
    print()
    print("Cells: SX instructions / median µs / p99 µs.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
