"""What tests/codegen/test_targets.py and tests/test_threads.py share: planar6 --qp builds (C only, once per session)
and compiling a list of sources with any compiler, in parallel."""

import json
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from conftest import ROOT, robot_files

GENERATED = ROOT / "generated"
C_TESTS = Path(__file__).parent / "c"
_qp_builds = {}
_objects = {}


def run(cmd, env=None, check=True):
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, env=env)
    if check:
        assert proc.returncode == 0, f"{cmd[0]} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


def qp_build(root: Path, backend: str) -> Path:
    """planar6 built with the embedded QP of `backend` (C sources only; osqp with 4 instances)."""
    import fndgen

    if backend not in _qp_builds:
        out = root / f"planar6_{backend}"
        fndgen.build(*robot_files("planar6"), out, compile=False, quiet=True, qp=True, qp_solver=backend,
                     qp_instances=4 if backend == "osqp" else 1)
        _qp_builds[backend] = out
    return _qp_builds[backend]


def manifest(folder: Path) -> dict:
    return json.loads((folder / "manifest.json").read_text())


def library_sources(folder: Path) -> list:
    return [folder / s for s in manifest(folder)["sources"]]


def qp_sources(folder: Path) -> tuple[list, list]:
    """(sources, include folders) of the QP library of a --qp build: solver, wrapper and QP-data kernels."""
    qp = manifest(folder)["qp"]
    return ([folder / s for s in qp["sources"] + qp["kernel_sources"]], [folder / i for i in qp["includes"]])


def compile_objects(cc: str, srcs, flags, includes) -> list:
    """`srcs` compiled with `cc flags -I...` into a temporary folder, once per session, one job per core."""
    from fndgen import toolchain

    key = (cc, tuple(map(str, srcs)), tuple(flags), tuple(map(str, includes)))
    if key not in _objects:
        out = Path(tempfile.mkdtemp(prefix="objs-"))
        objs = [out / f"{k:03d}_{Path(s).stem}.o" for k, s in enumerate(srcs)]
        order = sorted(range(len(srcs)), key=lambda k: -Path(srcs[k]).stat().st_size)
        toolchain.compile_parallel([([cc, *flags, *[f"-I{i}" for i in includes], "-c", str(srcs[k]), "-o",
                                      str(objs[k])], f"compiling {Path(srcs[k]).name}") for k in order])
        _objects[key] = objs
    return list(_objects[key])


def q0_define(folder: Path) -> str:
    """-DQ0_INIT={...}: the manifest's q0 as a C initialiser (exact decimal round trip)."""
    return "-DQ0_INIT={" + ", ".join(repr(float(v)) for v in manifest(folder)["q0"]) + "}"


def rel_diff(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(1.0, np.abs(b).max()))
