"""Command line: `fndgen build ROBOT.urdf TASKS.yaml -o OUT`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .errors import FndgenError


def _build(args) -> int:
    from .pipeline import build

    out = args.output or Path("generated") / Path(args.urdf).stem
    build(args.urdf, args.tasks, out, compile=not args.no_compile, quiet=args.quiet)
    return 0


def _scaling(args) -> int:
    from .analysis import run

    run(args.build_dir, args.samples, args.seed, args.json, args.plot, progress=not args.quiet)
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fndgen", description="Full natural decoupling controllers as C code.")
    sub = p.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="generate C controllers (and a shared library) from a URDF and tasks.yaml")
    b.add_argument("urdf", help="robot description (URDF)")
    b.add_argument("tasks", help="task list (YAML)")
    b.add_argument("-o", "--output", type=Path, help="build folder (default: generated/<urdf stem>)")
    b.add_argument("--no-compile", action="store_true", help="write the C sources only")
    b.add_argument("-q", "--quiet", action="store_true", help="no progress messages")
    b.set_defaults(run=_build)
    s = sub.add_parser("scaling", help="Sim #3: feedback scaling matrices over random configurations (Fig. 11)")
    s.add_argument("build_dir", type=Path)
    s.add_argument("--samples", type=int, default=100_000)
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--json", type=Path, help="write the result as JSON")
    s.add_argument("--plot", type=Path, help="write Fig. 11-style panels as PNG")
    s.add_argument("-q", "--quiet", action="store_true")
    s.set_defaults(run=_scaling)
    return p


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except FndgenError as e:
        print(f"fndgen: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("fndgen: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
