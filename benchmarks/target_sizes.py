"""Flash and stack per entry point of a generated folder on a Cortex-M7 (arm-none-eabi-gcc, newlib).

usage: python benchmarks/target_sizes.py [FOLDER ...] [--opt "-O2 ..."] [--only fnd,observer_step] [--jobs N]
(default folders: generated/lwr7 generated/upper17). Every source of the manifest (and the DAQP solver of a
--qp-solver daqp build) is compiled with
    arm-none-eabi-gcc -mcpu=cortex-m7 -mthumb -mfpu=fpv5-d16 -mfloat-abi=hard -std=c99 -Wall -Wextra -Werror
                      OPT -ffunction-sections -fdata-sections -fstack-usage -fcallgraph-info=su
(OPT default: the library's own per-file level, see fndgen.toolchain.optimisation_flag). Per entry point:
  flash = text + data (arm-none-eabi-size) of a link with --gc-sections and the entry point as the only
          root: "code" without libm and libc (calls out left unresolved), "+libm" with newlib linked in;
  stack = the entry point's own frame plus its deepest chain of callees in the generated code, from the
          .su frame sizes and the -fcallgraph-info call graph; calls out (libm, libc) count 0. DAQP's
          one recursion (pivot_last -> remove_constraint -> pivot_last, one round per constraint in the
          working set, at most n + 1) is added as n rounds of its frames: an upper bound.
Prints a Markdown table on stdout, progress on stderr.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET = ["-mcpu=cortex-m7", "-mthumb", "-mfpu=fpv5-d16", "-mfloat-abi=hard"]
WARN = ["-std=c99", "-Wall", "-Wextra", "-Werror"]
ANALYSIS = ["-ffunction-sections", "-fdata-sections", "-fstack-usage", "-fcallgraph-info=su"]
LARGE_SOURCE_BYTES = 600_000  # fndgen.toolchain.LARGE_SOURCE_BYTES: the library's -O0 threshold

NODE = re.compile(r'node: \{ title: "([^"]+)" label: "([^"]*)"')
FRAME = re.compile(r'\\n(\d+) bytes \(([^)]*)\)')
EDGE = re.compile(r'edge: \{ sourcename: "([^"]+)" targetname: "([^"]+)"')


def run(cmd):
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{cmd[0]} failed:\n{proc.stderr[-3000:]}")
    return proc.stdout


def entry_points(manifest):
    names = [e["c_name"] for e in manifest["entry_points"]]
    if manifest.get("observer"):
        names += [manifest["observer"]["init"], manifest["observer"]["step"]]
    if daqp(manifest):
        names += [f"{manifest['name']}_fnd_qp", f"{manifest['name']}_identity_qp"]
    return names


def daqp(manifest):
    """The manifest's QP part if the build has the DAQP solver (--qp-solver daqp; OSQP needs a clock)."""
    qp = manifest.get("qp")
    return qp if qp and qp.get("backend") == "daqp" else None


def sources(folder, manifest):
    """[(source, include folders)]: the library, and the DAQP solver and wrapper if the build has them."""
    out = [(s, ["."]) for s in manifest["sources"]]
    qp = daqp(manifest)
    if qp:
        out += [(s, qp["includes"]) for s in qp["sources"] if s not in qp["kernel_sources"]]
    return out


def needed(manifest, srcs, eps):
    """The sources that `eps` need: their kernels, the wrappers, gravity (the safe output)."""
    name, qp = manifest["name"], daqp(manifest)
    keep = {f"{name}.c", f"{name}_gravity.c"}
    for ep in eps:
        short = ep[len(name) + 1:]
        if short.startswith("observer"):
            keep |= {f"{name}_observer.c", f"{name}_observer_kernels.c"}
        elif short in ("fnd_qp", "identity_qp"):
            keep |= {f"{name}_qp_fnd_data.c", f"{name}_qp_identity_data.c", *qp["sources"]}
        else:
            keep.add(f"{name}_{short}.c")
    return [item for item in srcs if item[0] in keep]


def compile_all(folder, srcs, out, opt, jobs):
    def one(item):
        src, includes = item
        level = opt or (["-O0"] if (folder / src).stat().st_size > LARGE_SOURCE_BYTES else ["-O1"])
        obj = out / (Path(src).stem + ".o")
        run(["arm-none-eabi-gcc", *TARGET, *WARN, *level, *ANALYSIS, *[f"-I{folder / i}" for i in includes], "-c",
             folder / src, "-o", obj])
        print(f"  compiled {src}", file=sys.stderr)
        return obj

    with ThreadPoolExecutor(jobs) as pool:
        return list(pool.map(one, sorted(srcs, key=lambda s: -(folder / s[0]).stat().st_size)))


def call_graph(out):
    """({(file, function): frame bytes}, {(file, function): [callee names]}, {function: file} of non-static ones)."""
    frames, calls, defined = {}, {}, {}
    for ci in out.glob("*.ci"):
        text = ci.read_text()
        for name, label in NODE.findall(text):
            frame = FRAME.search(label)
            if frame:
                size, kind = frame.groups()
                if kind != "static":
                    raise SystemExit(f"{ci.name}: {name} has a {kind} frame; its stack is not bounded statically")
                frames[(ci.stem, name)] = int(size)
                calls.setdefault((ci.stem, name), [])
        for src, dst in EDGE.findall(text):
            calls.setdefault((ci.stem, src), []).append(dst)
    syms = {}
    for obj in out.glob("*.o"):
        for line in run(["arm-none-eabi-nm", "--defined-only", obj]).splitlines():
            parts = line.split()
            if len(parts) == 3 and parts[1] == "T":
                syms[parts[2]] = obj.stem
    for (unit, name) in frames:
        if syms.get(name) == unit:
            defined[name] = unit
    return frames, calls, defined


def deepest(node, frames, calls, defined, memo, path=()):
    """(bytes, chain, external callees, cycles) of the deepest call chain from `node` = (file, function)
    without repeating a function; `cycles` holds (frame bytes of one round, names) of each recursion met."""
    if node in memo:
        return memo[node]
    best, chain, ext, cycles = 0, [], set(), set()
    for callee in calls.get(node, []):
        target = (node[0], callee) if (node[0], callee) in frames else (
            (defined[callee], callee) if callee in defined else None)
        if target is None:
            ext.add(callee)
            continue
        if target in path + (node,):
            ring = (path + (node,))[(path + (node,)).index(target):]
            cycles.add((sum(frames[r] for r in ring), tuple(short(r[1]) for r in ring)))
            continue
        size, sub, sub_ext, sub_cycles = deepest(target, frames, calls, defined, memo, path + (node,))
        ext |= sub_ext
        cycles |= sub_cycles
        if size > best:
            best, chain = size, sub
    memo[node] = (frames[node] + best, [short(node[1]), *chain], ext, cycles)
    return memo[node]


def short(title):
    return title.rsplit(":", 1)[-1]


def flash(objs, roots, out, tag, with_libm):
    elf = out / f"{tag}{'_libm' if with_libm else ''}.elf"
    link = ["arm-none-eabi-gcc", *TARGET, "-nostartfiles", "-Wl,--gc-sections", f"-Wl,--entry={roots[0]}",
            *[f"-Wl,--undefined={r}" for r in roots], *objs, "-o", elf]
    link += ["-lm"] if with_libm else ["-nostdlib", "-Wl,--unresolved-symbols=ignore-all"]
    run(link)
    text, data, bss = (int(v) for v in run(["arm-none-eabi-size", elf]).splitlines()[1].split()[:3])
    return text + data


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="*", type=Path,
                    default=[ROOT / "generated" / "lwr7", ROOT / "generated" / "upper17"])
    ap.add_argument("--opt", default=None,
                    help="optimisation flags for every file (default: the library's per-file level)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", default=None, help="comma-separated entry points without the robot's prefix "
                    "(e.g. fnd,observer_step): compile only the sources they need")
    args = ap.parse_args(argv)
    opt = args.opt.split() if args.opt else None
    print(f"flags: {' '.join(TARGET + WARN)} {args.opt or '-O1 (-O0 for files > 600 kB)'}\n")
    print("| robot | entry point | flash code B | flash +libm B | stack B | deepest chain | calls out (libm, libc) |")
    print("|---|---|---:|---:|---:|---|---|")
    for folder in args.folders:
        manifest = json.loads((folder / "manifest.json").read_text())
        eps, srcs = entry_points(manifest), sources(folder, manifest)
        if args.only:
            short = args.only.split(",")
            eps = [e for e in eps if e[len(manifest["name"]) + 1:] in short]
            srcs = needed(manifest, srcs, eps)
        print(f"{manifest['name']}: compiling {len(srcs)} sources", file=sys.stderr)
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp)
            objs = compile_all(folder, srcs, out, opt, args.jobs)
            frames, calls, defined = call_graph(out)
            memo = {}
            for ep in eps:
                size, chain, ext, cycles = deepest((defined[ep], ep), frames, calls, defined, memo)
                code, total = flash(objs, [ep], out, ep, False), flash(objs, [ep], out, ep, True)
                stack, path = str(size), " > ".join(chain)
                if cycles:  # DAQP: pivot_last <-> remove_constraint, one round per active constraint
                    ring, names = max(cycles)
                    depth = manifest["dof"] + 1
                    stack = f"{size + (depth - 1) * ring} ({size} + {depth - 1} x {ring})"
                    path += f"; recursion {' > '.join(names)}, at most {depth} deep"
                print(f"| {manifest['name']} | {ep} | {code} | {total} | {stack} | {path} | "
                      f"{', '.join(sorted(ext)) or '-'} |")
            code, total = flash(objs, eps, out, "all", False), flash(objs, eps, out, "all", True)
            print(f"| {manifest['name']} | all {len(eps)} together | {code} | {total} | | | |")


if __name__ == "__main__":
    main()
