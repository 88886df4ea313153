#!/usr/bin/env python3
"""Compile time and peak memory of every translation unit of the Pinocchio-on-CasADi bridge, in one run.

Each unit of `fndgen.model.bridge_build.UNITS` is compiled with the bridge's own compiler and flags
(`fndgen.toolchain.bridge_flags()`) into a scratch folder, `--jobs` at a time (default 2, as the build does),
under `/usr/bin/time` for the wall time and the peak resident memory; optionally the same with `--opt` in place of
the flags' optimisation level, and the headers alone (bridge.hpp) to bound what a precompiled header can save.
Nothing is cached or installed. Prints a Markdown table on stdout; progress on stderr.

    python benchmarks/bridge_compile.py [--jobs 2] [--opt -O0] [--units crba.cpp ...]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from fndgen import toolchain
from fndgen.model import bridge_build


def compile_unit(cxx: str, flags: list[str], source: Path, out: Path) -> tuple[float, float]:
    """(wall seconds, peak resident MB) of one compile."""
    stats = out.with_suffix(".time")
    cmd = ["/usr/bin/time", "-f", "%e %M", "-o", str(stats), cxx, *flags, f"-I{bridge_build.SOURCE_DIR}",
           "-c", str(source), "-o", str(out)]
    subprocess.run(cmd, check=True, capture_output=True)
    wall, kb = stats.read_text().split()[-2:]
    return float(wall), float(kb) / 1024


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--opt", help="an optimisation flag to time next to the bridge's own (e.g. -O0)")
    ap.add_argument("--units", nargs="+", default=list(bridge_build.UNITS))
    args = ap.parse_args(argv)
    cxx = toolchain.compiler("c++")
    flags, _ = toolchain.bridge_flags()
    own = next(f for f in flags if f.startswith("-O"))
    variants = {own: flags}
    if args.opt:
        variants[args.opt] = [args.opt if f == own else f for f in flags]
    rows = {}
    with tempfile.TemporaryDirectory(prefix="fndgen-bridge-") as scratch:
        scratch = Path(scratch)
        header = scratch / "headers_only.cpp"
        header.write_text('#include "bridge.hpp"\n')
        for label, fl in variants.items():
            jobs = [(u, bridge_build.SOURCE_DIR / u) for u in args.units]
            print(f"bridge_compile: {label}, {len(jobs)} compiles, {args.jobs} at a time", file=sys.stderr, flush=True)
            start = time.monotonic()
            with ThreadPoolExecutor(max_workers=args.jobs) as pool:
                done = pool.map(lambda j: (j[0], compile_unit(cxx, fl, j[1], scratch / f"{label}_{Path(j[0]).stem}.o")),
                                jobs)
                for unit, result in done:
                    rows.setdefault(unit, {})[label] = result
            rows.setdefault("wall time, all units", {})[label] = (time.monotonic() - start, float("nan"))
            rows.setdefault("headers only (after)", {})[label] = compile_unit(cxx, fl, header, scratch / "headers.o")
    labels = list(variants)
    print(f"<!-- {cxx}; {os.cpu_count()} CPUs; load average {os.getloadavg()[0]:.2f} at the end; "
          f"{args.jobs} compiles at a time -->")
    print("| unit | " + " | ".join(f"{v} s | {v} peak MB" for v in labels) + " |")
    print("|---|" + "---:|---:|" * len(labels))
    for unit, by in rows.items():
        cells = [f"{by[v][0]:.1f} | " + ("–" if by[v][1] != by[v][1] else f"{by[v][1]:.0f}") for v in labels]
        print(f"| {unit} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
