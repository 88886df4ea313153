#!/usr/bin/env python3
"""Per-call latency of the embedded C QP controller `<robot>_fnd_qp` next to the closed-form `<robot>_fnd`,
measured in C in one process (benchmarks/qp_harness.c), bounds inactive and active (docs/qp.md, "Latency").

For each robot this builds the controller with `fndgen.build(..., qp=True)` (or reuses a current `--qp` build
under --build-root), compiles qp_harness.c with the build's C and the embedded OSQP sources (gcc -std=c99 -O3,
no -march=native), draws random states within the joint limits (`latency.random_states`, the same as
benchmarks/latency.py) and runs the harness pinned to one core. Bounds per state (set outside the timing):
inactive tau_max = -tau_min = 2|tau_FND| + 1 (the QP returns tau_FND), active 0.5|tau_FND| (every joint bound
binds). Consecutive calls use unrelated random states, so the warm start helps little: closer to a worst
case than to a control loop, where consecutive states are 1 ms apart.

    python benchmarks/qp_latency.py [--robots planar6 lwr7] [--calls 20000] [--states 1000] [--build-root DIR]
Prints a Markdown table on stdout; progress on stderr.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import latency  # noqa: E402  (benchmarks/latency.py: robot files, states, pinning, CPU model)
from fndgen import codegen  # noqa: E402

HARNESS = HERE / "qp_harness.c"
ROBOTS = ("planar6", "lwr7")
CFLAGS = latency.CFLAGS


def say(msg: str) -> None:
    print(f"qp_latency: {msg}", file=sys.stderr, flush=True)


def compile_harness(folder: Path, exe: Path) -> None:
    """qp_harness.c + the build's C + the QP sources; the timed paths (`<robot>.c`, `<robot>_fnd.c`, the QP-data
    kernel, OSQP, `<robot>_qp.c`) at -O3, kernels that are only linked at -O0."""
    m = json.loads((folder / codegen.MANIFEST).read_text())
    name, n, info = m["name"], m["dof"], m["qp"]
    cc = os.environ.get("CC", "gcc")
    defs = [f'-DROBOT_HEADER="{name}.h"', f'-DQP_HEADER="{name}_qp.h"', f"-DFND={name}_fnd",
            f"-DFNDQP={name}_fnd_qp", f"-DNDOF={n}", f"-DDEFAULT_GAINS={name}_default_gains",
            f"-DSETTINGS={name}_qp_set_settings"]
    inc = [f"-I{folder / i}" for i in info["includes"]]
    sources = list(dict.fromkeys(m["sources"] + info["kernel_sources"] + info["sources"]))
    timed = {f"{name}.c", f"{name}_fnd.c", f"{name}_qp_fnd_data.c", f"{name}_gravity.c"} | set(info["sources"])
    objdir = exe.with_name(exe.name + ".obj")
    objdir.mkdir(exist_ok=True)
    obj = {s: objdir / (s.replace("/", "__")[:-2] + ".o") for s in sources}
    jobs = [[cc, *CFLAGS, *defs, *inc, "-c", str(HARNESS), "-o", str(objdir / "harness.o")]]
    for s in sources:
        opt = CFLAGS if s in timed else ["-std=c99", "-O0"]
        jobs.append([cc, *opt, *inc, "-c", str(folder / s), "-o", str(obj[s])])
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        for _ in pool.map(lambda c: subprocess.run(c, check=True), jobs):
            pass
    subprocess.run([cc, str(objdir / "harness.o"), *map(str, obj.values()), "-o", str(exe), "-lm"], check=True)


def run_harness(exe: Path, calls: int, states: Path, warm_start: int = 1) -> dict:
    p = subprocess.run([str(exe), str(calls), str(states), str(warm_start)], capture_output=True, text=True,
                       check=True)
    out = {}
    for line in p.stdout.splitlines():
        name, med, p99, mx, solved = line.split()
        out[name] = dict(median=float(med), p99=float(p99), max=float(mx), solved=float(solved))
    return out


fmt = latency.fmt


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=list(ROBOTS), metavar="ROBOT")
    ap.add_argument("--calls", type=int, default=20_000, help="timed calls per case (default 20000)")
    ap.add_argument("--states", type=int, default=1000, help="random states the calls cycle through")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--build-root", type=Path, help="folder holding (or receiving) <robot>/ --qp builds")
    args = ap.parse_args(argv)
    from reference import Reference  # tests/reference.py, on the path through latency.py

    res = {}
    with tempfile.TemporaryDirectory(prefix="fndgen-qp-latency-") as scratch:
        scratch = Path(scratch)
        exes, files = {}, {}
        for r in args.robots:
            folder = latency.build_dir(r, args.build_root, scratch, qp=True)
            exes[r] = scratch / f"qp_harness_{r}"
            say(f"{r}: compiling the harness ({' '.join(CFLAGS)})")
            compile_harness(folder, exes[r])
            say(f"{r}: drawing {args.states} random states")
            files[r] = scratch / f"states_{r}.bin"
            latency.random_states(Reference(*latency.robot_files(r)), args.states, args.seed).tofile(files[r])
        pinned = latency.pin_to_one_core()
        say(pinned)
        for r in args.robots:
            say(f"{r}: timing {args.calls} calls per case")
            res[r] = run_harness(exes[r], args.calls, files[r])
    print(f"CPU: {latency.cpu_model()}, {pinned}; gcc {' '.join(CFLAGS)}; {args.calls} calls per case over "
          f"{args.states} random states (seed {args.seed}), warm start on, active-set polish on.\n")
    print("| robot | `<robot>_fnd` median / p99 µs | `fnd_qp`, bounds inactive: median / p99 µs | solved | "
          "`fnd_qp`, bounds active: median / p99 µs | solved | QP / FND (median, inactive / active) |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for r, d in res.items():
        f, a, b = d["fnd"], d["fnd_qp_inactive"], d["fnd_qp_active"]
        print(f"| {r} | {fmt(f['median'])} / {fmt(f['p99'])} | {fmt(a['median'])} / {fmt(a['p99'])} | "
              f"{100 * a['solved']:.1f} % | {fmt(b['median'])} / {fmt(b['p99'])} | {100 * b['solved']:.1f} % | "
              f"{a['median'] / f['median']:.0f}× / {b['median'] / f['median']:.0f}× |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
