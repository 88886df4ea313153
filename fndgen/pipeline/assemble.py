"""`fndgen build`: spec -> dynamics -> tasks -> laws -> codegen, into a fresh folder swapped in at the end."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

import casadi as ca
import numpy as np

from fndgen.codegen import controller as codegen
from fndgen.codegen import qp as qp_mod
from fndgen.model import dynamics
from fndgen.model import spec as spec_mod
from fndgen.model import tasks as tasks_mod
from fndgen.errors import FndgenError
from fndgen.laws import LawInputs, TaskSpaceDynamics, entry_points, observer
from fndgen.codegen.manifest import Manifest

#: σ_min(J(q0)) below this is reported as a singular reference configuration.
SINGULAR_THRESHOLD = 1e-6
#: an Euler pitch closer than this to ±π/2 at q0 is reported as gimbal lock [rad].
EULER_LOCK_MARGIN = 1e-6


def _say(msg: str, quiet: bool) -> None:
    if not quiet:
        print(f"fndgen: {msg}", file=sys.stderr, flush=True)


def check_output_folder(out: Path) -> None:
    """Refuse an -o that is a file, unwritable, or a folder holding anything but an fndgen build."""
    if out.exists() and not out.is_dir():
        raise FndgenError(f"{out}: output path exists and is not a folder")
    if out.is_dir() and any(out.iterdir()):
        manifest = out / codegen.MANIFEST
        try:
            ok = json.loads(manifest.read_text()).get("generator") == codegen.GENERATOR
        except (OSError, ValueError, AttributeError):
            ok = False
        if not ok:
            raise FndgenError(f"{out}: folder is not empty and holds no earlier fndgen build; refusing to replace it")


def singular_tasks(spec, J: np.ndarray) -> tuple[float, list[str]]:
    """σ_min(J) and the tasks whose rows carry the weakest left singular direction."""
    U, s, _ = np.linalg.svd(J)
    weak = U[:, -1]
    return float(s[-1]), [t.name for t, sl in zip(spec.tasks, spec.task_slices()) if np.linalg.norm(weak[sl]) > 0.1]


def reference_configuration_problem(spec, x0: np.ndarray, J0: np.ndarray) -> str | None:
    """Assumption 4 at q0: J(q0) must be invertible; the message names the tasks along the weakest direction.
    An Euler pitch at ±π/2 (gimbal lock of the Euler-rate map) is named first: J is not finite there."""
    for name, i in spec.euler_pitches():
        if abs(abs(x0[i]) - np.pi / 2) < EULER_LOCK_MARGIN:
            return (f"{spec.tasks_path}: task '{name}': the Euler pitch at q0 is {x0[i]:.6g} rad, at the "
                    "singularity ±π/2 of its Euler angles; choose another q0 or Euler convention")
    if not (np.all(np.isfinite(x0)) and np.all(np.isfinite(J0))):
        return f"{spec.tasks_path}: x(q0) or J(q0) is not finite"
    s = np.linalg.svd(J0, compute_uv=False)
    if s[-1] >= SINGULAR_THRESHOLD * max(1.0, s[0]):
        return None
    sigma, involved = singular_tasks(spec, J0)
    return (f"{spec.tasks_path}: J is singular at q0 (sigma_min = {sigma:.3g}); "
            f"tasks involved: {', '.join(involved)}")


def prepare(spec: spec_mod.RobotSpec, quiet: bool = True) -> tuple[TaskSpaceDynamics, str | None]:
    """What `build` and `check` share: the task-space model of `spec` (the bridge runs, nothing is
    compiled) and the reason a build stops at the reference configuration (None when J(q0) is invertible)."""
    _say(f"{spec.name}: {spec.dof} DOF, {len(spec.tasks)} tasks; symbolic dynamics from Pinocchio", quiet)
    dyn = dynamics.build(spec)
    ts = TaskSpaceDynamics(spec, dyn, tasks_mod.build(spec, dyn))
    x0, J0 = (np.array(v) for v in ca.Function("xJ", [ts.q], [ts.x, ts.J])(spec.q0))
    return ts, reference_configuration_problem(spec, x0.ravel(), J0)


def _swap_in(tmp: Path, out: Path) -> None:
    old = None
    if out.exists():
        old = out.with_name(f".{out.name}.old-{os.getpid()}")
        os.replace(out, old)
    os.replace(tmp, out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def _make_staging_folder(out: Path) -> Path:
    """An empty sibling of `out` to build into; swapped in only when everything succeeded."""
    try:
        out.resolve().parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.resolve().parent))
    except OSError as e:
        raise FndgenError(f"{out}: output location is not writable ({e.strerror})") from None
    umask = os.umask(0)
    os.umask(umask)
    tmp.chmod(0o777 & ~umask)
    return tmp


def generate(spec: spec_mod.RobotSpec, entries, observer_kernels, outdir: Path, qp: bool = False,
             qp_solver: str = "osqp", qp_instances: int = 1) -> Manifest:
    """Every emitted file of the build into `outdir` (codegen, and with `qp` the embedded QP solver,
    `qp_solver` "osqp" or "daqp", OSQP with `qp_instances` instances), then manifest.json, written once
    from both parts."""
    manifest, ctx = codegen.generate(spec, entries, observer_kernels, outdir)
    if qp:
        manifest = dataclasses.replace(manifest, qp=qp_mod.emit_solver(outdir, spec, ctx, manifest,
                                                                       backend=qp_solver,
                                                                       instances=qp_instances))
    manifest.write(outdir)
    return manifest


def build(urdf, tasks_file, out, compile: bool = True, quiet: bool = False, qp: bool = False,
          optimisation: str | None = None, qp_solver: str = "osqp", qp_instances: int = 1) -> Manifest:
    """Generate the controller C code (and its shared library) for `urdf` + `tasks_file` into `out`;
    `optimisation` (e.g. "-O0") overrides the library's per-file optimisation level; `qp_solver` names the
    embedded QP solver of a `qp` build ("osqp", the default, or "daqp"; docs/qp.md), `qp_instances` the
    number of OSQP instances (workspaces bound at once)."""
    out = Path(out)
    start = time.monotonic()
    check_output_folder(out)
    qp_mod.check_backend(qp_solver)
    qp_mod.check_instances(qp_instances, qp_solver)
    spec = spec_mod.load(urdf, tasks_file)
    tmp = _make_staging_folder(out)
    try:
        ts, problem = prepare(spec, quiet)
        if problem:
            raise FndgenError(problem)
        entries = entry_points(ts, LawInputs.symbols(spec.dof))
        what = f" and the embedded {qp_solver.upper()} solver" if qp else ""
        _say(f"generating C{what} ({time.monotonic() - start:.1f} s)", quiet)
        manifest = generate(spec, entries, observer.kernels(ts), tmp, qp=qp, qp_solver=qp_solver,
                            qp_instances=qp_instances)
        if compile:
            _say(f"compiling {len(manifest.sources)} C files ({time.monotonic() - start:.1f} s)", quiet)
            codegen.library(tmp, manifest, optimisation).build(tmp / manifest.library)
            if qp:
                _say(f"compiling the embedded {qp_solver.upper()} solver ({time.monotonic() - start:.1f} s)", quiet)
                qp_mod.library(tmp, manifest).build(tmp / manifest.qp.library)
        _swap_in(tmp, out)
    except OSError as e:
        shutil.rmtree(tmp, ignore_errors=True)
        raise FndgenError(f"{out}: cannot write the build ({e.strerror}: {e.filename})") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    _say(f"wrote {out} ({time.monotonic() - start:.1f} s)", quiet)
    return manifest
