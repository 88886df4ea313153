#!/usr/bin/env python3
"""Per-call latency of the embedded C QP controller `<robot>_fnd_qp` next to the closed-form `<robot>_fnd`,
measured in C in one process (benchmarks/qp_harness.c), on what a control loop sees and on a worst case
(docs/qp.md, "Latency").

For each robot this builds the controller with `fndgen.build(..., qp=True)` (or reuses a current `--qp` build
under --build-root), compiles qp_harness.c with the build's C and the embedded OSQP sources (gcc -std=c99 -O3,
no -march=native) and runs it pinned to one core on three state sets:

* trajectory: the consecutive states (q, dq, x_d, dx_d, ddx_d) of the closed-loop `fnd_qp` run of the robot's
  torque-limit scenario (TRAJECTORIES), with its gains and torque limits, in order: every call is warm started
  from the previous step's solution, as in the loop; the solver is reset at the start of each pass;
* random, bounds active: unrelated random states within the joint limits (`latency.random_states`, as
  benchmarks/latency.py), tau_max = -tau_min = 0.5 |tau_FND| (every joint binds), default gains: the worst case;
* random, bounds inactive: the same states, tau_max = -tau_min = 2 |tau_FND| + 1 (the QP returns tau_FND).

Next to the wall-clock times it reports the thread CPU time of the same calls (CLOCK_THREAD_CPUTIME_ID),
which leaves out the time the harness was preempted by other processes on its core.

With --daqp the harness also runs every state through the DAQP backend (`fndgen build --qp-solver daqp`, a
dense dual active-set solver; built into <build-root>/<robot>_daqp or reused) in the same process (see
qp_harness_daqp.c). `--harness-args` passes settings to the harness (e.g. eps=1e-5 check=5 budget_us=300).

    python benchmarks/qp_latency.py [--robots planar6 lwr7 upper17] [--passes 5] [--calls 20000]
                                    [--build-root DIR] [--daqp] [--harness-args k=v ...]
Prints one Markdown table on stdout; progress on stderr.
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

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import latency  # noqa: E402  (benchmarks/latency.py: robot files, states, pinning, CPU model)
import fndgen  # noqa: E402
from fndgen.codegen import controller as codegen  # noqa: E402
from fndgen.sim import scenario  # noqa: E402
from fndgen import sim  # noqa: E402

HARNESS = HERE / "qp_harness.c"
HARNESS_DAQP = HERE / "qp_harness_daqp.c"
ROBOTS = ("planar6", "lwr7", "upper17")
#: The closed-loop torque-limit scenario per robot (robots/<robot>/scenarios/).
TRAJECTORIES = {"planar6": "qp_step.yaml", "lwr7": "qp_step.yaml", "upper17": "qp_tracking.yaml"}
CFLAGS = latency.CFLAGS
#: The DAQP wrapper's API (templates/qp_daqp.h.in), renamed in the harness: the OSQP build has the same names.
DAQP_API = ("_qp_init", "_qp_workspace_size", "_fnd_qp", "_identity_qp", "_qp_default_tau_limits",
            "_qp_set_joint_limits", "_qp_set_settings", "_qp_reset", "_qp_last_info")


def say(msg: str) -> None:
    print(f"qp_latency: {msg}", file=sys.stderr, flush=True)


def daqp_build_dir(robot: str, build_root: Path | None, scratch: Path) -> Path:
    """A current `--qp-solver daqp` build of `robot` under `build_root` (<robot>_daqp), else a new one."""
    urdf, tasks = latency.robot_files(robot)
    out = (build_root or scratch) / f"{robot}_daqp"
    if latency._current_build(out, robot, urdf, tasks) and \
            json.loads((out / codegen.MANIFEST).read_text()).get("qp", {}).get("backend") == "daqp":
        say(f"{robot}: reusing the DAQP build in {out}")
        return out
    say(f"{robot}: building (--qp-solver daqp) into {out} ...")
    fndgen.build(urdf, tasks, out, quiet=True, qp=True, qp_solver="daqp")
    return out


def compile_harness(folder: Path, exe: Path, daqp: Path | None = None) -> None:
    """qp_harness.c + the build's C + the QP sources (+ the DAQP build's solver, API renamed); the timed paths
    (`<robot>.c`, `<robot>_fnd.c`, the QP-data kernel, OSQP, `<robot>_qp.c`, DAQP) at -O3, kernels that are
    only linked at -O0."""
    m = json.loads((folder / codegen.MANIFEST).read_text())
    name, n, info = m["name"], m["dof"], m["qp"]
    cc = os.environ.get("CC", "gcc")
    defs = [f'-DROBOT_HEADER="{name}.h"', f'-DQP_HEADER="{name}_qp.h"', f"-DROBOT={name}", f"-DNDOF={n}"]
    inc = [f"-I{folder / i}" for i in info["includes"]]
    harness_inc = [f"-I{folder / d}" for d in (".", "qp", "qp/osqp", "qp/osqp/inc/public")]
    sources = [folder / s for s in dict.fromkeys(m["sources"] + info["kernel_sources"] + info["sources"])]
    timed = {f"{name}.c", f"{name}_fnd.c", f"{name}_qp_fnd_data.c", f"{name}_gravity.c"} | set(info["sources"])
    timed = {folder / s for s in timed}
    objdir = exe.with_name(exe.name + ".obj")
    objdir.mkdir(exist_ok=True)
    jobs = []
    if daqp is not None:
        defs.append("-DWITH_DAQP")
        dinfo = json.loads((daqp / codegen.MANIFEST).read_text())["qp"]
        renames = [f"-D{name}{f}=daqp_{name}{f}" for f in DAQP_API]
        dinc = [f"-I{daqp / i}" for i in dinfo["includes"]]
        hdr = f'-DQP_HEADER="{daqp / dinfo["header"]}"'
        for i, s in enumerate([HARNESS_DAQP, *(daqp / f for f in dinfo["sources"])]):
            jobs.append([cc, *CFLAGS, f"-DROBOT={name}", f"-DNDOF={n}", hdr, *renames, *dinc, "-c", str(s), "-o",
                         str(objdir / f"daqp{i}_{s.stem}.o")])
    obj = {s: objdir / f"{i}_{s.stem}.o" for i, s in enumerate(sources)}
    jobs.append([cc, *CFLAGS, *defs, *harness_inc, "-c", str(HARNESS), "-o", str(objdir / "harness.o")])
    for s in sources:
        opt = CFLAGS if s in timed else ["-std=c99", "-O0"]
        jobs.append([cc, *opt, *inc, "-c", str(s), "-o", str(obj[s])])
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        for _ in pool.map(lambda c: subprocess.run(c, check=True), jobs):
            pass
    objects = sorted(map(str, objdir.glob("*.o")))
    subprocess.run([cc, *objects, "-o", str(exe), "-lm"], check=True)


def trajectory(ctrl, robot: str):
    """(records, K, D, bound-active fraction) of the closed-loop fnd_qp run of the robot's torque-limit scenario."""
    sc = scenario.Scenario.load(latency.ROOT / "robots" / robot / "scenarios" / TRAJECTORIES[robot])
    res = sim.simulate(ctrl, sc, "fnd_qp", progress=False, record="lean")
    if res.diverged:
        raise SystemExit(f"{robot}: the fnd_qp run of {sc.name} diverged ({res.reason})")
    st = scenario.resolve(ctrl, sc)
    refs = [st.reference(t) for t in res.t]
    k = len(res.t)
    lo, hi = np.broadcast_to(res.tau_min, (k, ctrl.n)), np.broadcast_to(res.tau_max, (k, ctrl.n))
    rec = np.stack([res.q, res.dq, *(np.array([r[i] for r in refs]) for i in range(3)), lo, hi], axis=1)
    return rec, st.K, st.D, float(np.mean(res.at_limit().any(axis=1))), sc.name


def random_cases(ctrl, robot: str, count: int, seed: int):
    """(active, inactive) records on the random states, and the default gains."""
    from reference import Reference  # tests/reference.py, on the path through latency.py

    states = latency.random_states(Reference(*latency.robot_files(robot)), count, seed)
    K, D = ctrl.gains()
    tau = np.array([ctrl.fnd(*s, K=K, D=D) for s in states])
    act, inact = 0.5 * np.abs(tau), 2 * np.abs(tau) + 1
    return (np.concatenate([states, -act[:, None], act[:, None]], axis=1),
            np.concatenate([states, -inact[:, None], inact[:, None]], axis=1), K, D)


def write_case(folder: Path, tag: str, rec, K, D) -> tuple[Path, Path]:
    s, g = folder / f"{tag}.states", folder / f"{tag}.gains"
    np.ascontiguousarray(rec, float).tofile(s)
    np.concatenate([np.asarray(K, float).reshape(-1, order="F"), np.asarray(D, float).reshape(-1, order="F")]).tofile(g)
    return s, g


def run_harness(exe: Path, calls: int, files, extra=()) -> dict:
    p = subprocess.run([str(exe), str(calls), *map(str, files), *extra], capture_output=True, text=True)
    if p.returncode:
        raise SystemExit(f"{exe.name} failed ({p.returncode}): {p.stderr.strip()}")
    out = {}
    for line in p.stdout.splitlines():
        kv = dict(item.split("=", 1) for item in line.split())
        case = kv.pop("case")
        out[case] = {k: float(v) for k, v in kv.items()}
    return out


fmt = latency.fmt


def table(results: dict, daqp: bool) -> str:
    head = ["robot", "states", "calls", "bound active", "`fnd` median / p99 µs", "`fnd_qp` median / p99 / max µs",
            "p99 / max, calls at a bound µs", "CPU time p99 / max µs", "OSQP iterations median / p99 / max", "solved"]
    if daqp:
        head += ["DAQP median / p99 / max µs", "CPU time p99 / max µs", "DAQP iterations median / p99 / max",
                 "DAQP solved", "max rel. τ diff."]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * 3 + "---:|" * (len(head) - 3)]
    for (robot, case), (calls, d) in results.items():
        f, q = d["fnd"], d["fnd_qp"]
        row = [robot, case, str(calls), f"{100 * q['active']:.1f} %", f"{fmt(f['median'])} / {fmt(f['p99'])}",
               f"{fmt(q['median'])} / {fmt(q['p99'])} / {fmt(q['max'])}",
               "–" if q["active"] == 0 else f"{fmt(q['active_p99'])} / {fmt(q['active_max'])}",
               f"{fmt(q['cpu_p99'])} / {fmt(q['cpu_max'])}", f"{q['it_med']:.0f} / {q['it_p99']:.0f} / {q['it_max']:.0f}", f"{100 * q['solved']:.2f} %"]
        if daqp:
            a = d["daqp"]
            row += [f"{fmt(a['median'])} / {fmt(a['p99'])} / {fmt(a['max'])}",
                    f"{fmt(a['cpu_p99'])} / {fmt(a['cpu_max'])}", f"{a['it_med']:.0f} / {a['it_p99']:.0f} / {a['it_max']:.0f}", f"{100 * a['solved']:.2f} %",
                    f"{a['rel_err_max']:.1e}"]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", nargs="+", default=list(ROBOTS), metavar="ROBOT")
    ap.add_argument("--calls", type=int, default=20_000, help="timed calls per random case (default 20000)")
    ap.add_argument("--passes", type=int, default=5, help="passes over each trajectory (default 5)")
    ap.add_argument("--states", type=int, default=1000, help="random states the random cases cycle through")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--build-root", type=Path, help="folder holding (or receiving) <robot>/ --qp builds")
    ap.add_argument("--daqp", action="store_true", help="also time the DAQP backend on the same states")
    ap.add_argument("--harness-args", nargs="*", default=[], metavar="KEY=VALUE",
                    help="harness settings: warm, polish, eps, check, arho, maxiter, budget_us")
    args = ap.parse_args(argv)

    results, notes = {}, []
    with tempfile.TemporaryDirectory(prefix="fndgen-qp-latency-") as scratch:
        scratch = Path(scratch)
        jobs = []
        for r in args.robots:
            folder = latency.build_dir(r, args.build_root, scratch, qp=True)
            exe = scratch / f"qp_harness_{r}"
            say(f"{r}: compiling the harness ({' '.join(CFLAGS)})")
            compile_harness(folder, exe, daqp_build_dir(r, args.build_root, scratch) if args.daqp else None)
            ctrl = fndgen.load(folder)
            say(f"{r}: closed-loop run of {TRAJECTORIES[r]}")
            rec, K, D, frac, scname = trajectory(ctrl, r)
            notes.append(f"{r}: {scname}, {len(rec)} steps, the run's torque at a bound in {100 * frac:.1f} % "
                         "of the steps")
            jobs.append((r, "trajectory", exe, args.passes * len(rec), write_case(scratch, f"{r}_traj", rec, K, D)))
            say(f"{r}: {args.states} random states")
            act, inact, K, D = random_cases(ctrl, r, args.states, args.seed)
            jobs.append((r, "random, bounds active", exe, args.calls, write_case(scratch, f"{r}_act", act, K, D)))
            jobs.append((r, "random, bounds inactive", exe, args.calls, write_case(scratch, f"{r}_in", inact, K, D)))
        pinned = latency.pin_to_one_core()
        say(pinned)
        for r, case, exe, calls, files in jobs:
            say(f"{r}: timing {case} ({calls} calls)")
            results[(r, case)] = (calls, run_harness(exe, calls, files, args.harness_args))
    print(f"CPU: {latency.cpu_model()}, {pinned}; gcc {' '.join(CFLAGS)}; warm start and active-set polish on "
          f"unless set otherwise; harness settings: {' '.join(args.harness_args) or 'the build defaults'}.")
    print("Trajectories: " + "; ".join(notes) + f"; {args.passes} passes each. Random: {args.calls} calls over "
          f"{args.states} states (seed {args.seed}).\n")
    print(table(results, args.daqp))
    return 0


if __name__ == "__main__":
    sys.exit(main())
