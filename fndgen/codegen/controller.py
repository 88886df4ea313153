"""Render the entry points as standalone C99 (CasADi code generation), a friendly header,
CMake, a manifest, and compile a shared library for the Python runtime.

Each entry point `<robot>_<name>` becomes one CasADi kernel file `<robot>_<name>.c` plus a
fixed-size wrapper in `<robot>.c`/`<robot>.h` whose work arrays live on the caller's stack:
no heap, no mutable globals, re-entrant.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import casadi as ca

from fndgen import __version__
from fndgen.codegen import templating
from fndgen import status, toolchain
from fndgen.laws import EntryPoint
from fndgen.laws.observer import ObserverKernels
# MANIFEST and GENERATOR are re-exported for the pipeline and the runtime.
from fndgen.codegen.manifest import FILE as MANIFEST, GENERATOR, EntryPointInfo, Manifest, Port  # noqa: F401
from fndgen.model.spec import RobotSpec

#: Options of the generated kernels: double precision, one shared CSE pass per function.
FUNCTION_OPTIONS = {"cse": True}
CODEGEN_OPTIONS = {"with_header": True, "casadi_int": "int", "verbose": False}
#: Flags of the CMake target (gcc/clang): FMA contraction where the CPU has it, no errno from libm,
#: no trap assumptions. NaN/Inf still propagate, which the status checks rely on (no -ffast-math).
#: A frame pointer makes the kernels' many spill slots rbp- instead of rsp-relative (no SIB byte:
#: about 5 % less code, which these straight-line kernels are bound by; docs/latency.md).
RT_C_FLAGS = ["-ffp-contract=fast", "-fno-math-errno", "-fno-trapping-math", "-fno-omit-frame-pointer"]
def _kernel(spec: RobotSpec, e: EntryPoint) -> ca.Function:
    outputs = e.outputs + ([e.guard] if e.guard is not None else [])
    return ca.Function(e.kernel_name(spec), [p.expr for p in e.inputs],
                       [ca.densify(p.expr) for p in outputs],
                       [p.name for p in e.inputs], [p.name for p in outputs], FUNCTION_OPTIONS)


#: Default singularity threshold on the estimate 1/||J⁻¹||_F ≤ σ_min(J) ≤ √n/||J⁻¹||_F.
SIGMA_MIN_DEFAULT = 1e-6


_PARAMS = re.compile(r"^((?:static |CASADI_SYMBOL_EXPORT )?[a-z_ ]+\*? ?[A-Za-z0-9_]+\(([^)]*)\) ?\{)$", re.M)


def _mark_parameters_used(c_source: str) -> str:
    """CasADi leaves some parameters unused (iw, w, mem); mark them so -Wextra -Werror passes."""
    def add(match):
        names = [p.split()[-1].lstrip("*") for p in match.group(2).split(",") if p.strip() not in ("", "void")]
        return match.group(1) + ("\n  " + " ".join(f"(void){n};" for n in names) if names else "")
    return _PARAMS.sub(add, c_source)


#: Manifest note on a task with `damping_ratio` (laws/damping.py, docs/damping.md).
DAMPING_BY_RATIO = ("D_ii = zeta (L^1/2 K_ii^1/2 + K_ii^1/2 L^1/2) inside the laws, L the desired inertia of each law's "
                    "closed loop (fnd, pdplus, qp_fnd_data: Omega_ii(q); id1, qp_identity_data: I; id2: Omega_d_ref_ii; "
                    "nullspace: Lambda_i(q)); the D input block of this task is not read")


def _shape(expr: ca.SX) -> list[int]:
    return [int(expr.size1()), int(expr.size2())]


def _port(p) -> dict:
    return {"name": p.name, "size": int(p.expr.numel()), "doc": p.doc}


def _work(f: ca.Function) -> dict:
    return {"arg": f.sz_arg(), "res": f.sz_res(), "iw": f.sz_iw(), "w": f.sz_w()}


def context(spec: RobotSpec, entries: list[EntryPoint], kernels: list[ca.Function],
            observer_functions: list[ca.Function]) -> dict:
    """The plain values every controller template is rendered from (fndgen/templates/robot.*.in,
    observer.*.in, CMakeLists.txt.in, closed_loop.c.in)."""
    K, D = spec.default_gains()
    code, meaning = status.OBSERVER["BAD_ARGUMENT"]
    return {
        "robot": spec.name, "ROBOT": spec.name.upper(), "n": spec.dof, "version": __version__,
        "urdf": spec.urdf_path.name, "tasks_file": spec.tasks_path.name,
        "tasks": [{"name": t.name, "kind": t.kind, "damping_ratio": t.damping_ratio, "start": s.start, "stop": s.stop}
                  for t, s in zip(spec.tasks, spec.task_slices())],
        "status_codes": [{"code": c, "value": v, "meaning": m} for c, (v, m) in status.CONTROLLER.items()],
        "sigma_min": SIGMA_MIN_DEFAULT,
        "entries": [{"name": e.name, "doc": e.doc, "kernel": e.kernel_name(spec), "batch": e.batch,
                     "inputs": [_port(p) for p in e.inputs], "outputs": [_port(p) for p in e.outputs],
                     "guard": e.guard.name if e.guard is not None else None, "work": _work(f)}
                    for e, f in zip(entries, kernels)],
        "K": K.flatten(order="F").tolist(), "D": D.flatten(order="F").tolist(), "q0": spec.q0.tolist(),
        "observer_work": {kind: _work(f) for kind, f in zip(("init", "step"), observer_functions)},
        "observer_state_bytes": observer_state_bytes(spec.dof),
        "bad_argument": {"value": code, "meaning": meaning},
        "rt_c_flags": RT_C_FLAGS, "example": EXAMPLE,
    }


EXAMPLE = "examples/closed_loop.c"


OBSERVER_STATE_FIELDS = ("p", "beta", "tau_ext", "F_ext")

def observer_state_bytes(n: int) -> int:
    """sizeof(<ROBOT>_observer_state): n doubles per field and the time (checked at C compile time)."""
    return 8 * (len(OBSERVER_STATE_FIELDS) * n + 1)


def _observer_functions(spec: RobotSpec, obs: ObserverKernels) -> list[ca.Function]:
    return [ca.Function(f"{spec.name}_observer_{kind}_kernel", [e for _, e in ins], [ca.densify(e) for _, e in outs],
                        [k for k, _ in ins], [k for k, _ in outs], FUNCTION_OPTIONS)
            for kind, ins, outs in (("init", obs.init_inputs, obs.init_outputs),
                                    ("step", obs.step_inputs, obs.step_outputs))]


def _casadi_sources(base: str, functions: list[ca.Function], outdir: Path) -> str:
    """`<base>.c/.h` written by CasADi's code generator; returns the source's name."""
    cg = ca.CodeGenerator(base + ".c", CODEGEN_OPTIONS)
    for f in functions:
        cg.add(f)
    cg.generate(str(outdir) + os.sep)
    path = outdir / (base + ".c")
    path.write_text(_mark_parameters_used(path.read_text()))
    return base + ".c"


def _observer_manifest(spec: RobotSpec, functions: list[ca.Function]) -> dict:
    vec = lambda *names: [{"name": k, "shape": [1, 1] if k == "dt" else [spec.dof, 1]} for k in names]  # noqa: E731
    return {
        "init": f"{spec.name}_observer_init", "step": f"{spec.name}_observer_step",
        "state_type": f"{spec.name.upper()}_observer_state", "state_bytes": observer_state_bytes(spec.dof),
        "state_fields": [*OBSERVER_STATE_FIELDS, "t"],
        "init_inputs": vec("q", "dq"),
        "step_inputs": vec("q", "dq", "tau", "dt", "K_O"),
        "step_outputs": vec("tau_ext_hat", "F_ext_hat"),
        "work": {kind: _work(f) for kind, f in zip(("init", "step"), functions)},
        "status_codes": {code: {"value": v, "meaning": m} for code, (v, m) in status.OBSERVER.items()},
    }


def _manifest(spec: RobotSpec, entries: list[EntryPoint], kernels: list[ca.Function],
              sources: list[str], observer: dict) -> Manifest:
    K, D = spec.default_gains()
    joint_units = ["m" if t == "prismatic" else "rad" for t in spec.joint_types]
    tasks = []
    for t, s in zip(spec.tasks, spec.task_slices()):
        tasks.append({
            "name": t.name, "type": t.kind, "description": t.description, "dim": t.dim,
            "start": s.start, "stop": s.stop, "units": t.units(), "angular": t.angular(),
            **({"frame": t.frame} if t.frame else {}),
            **({"relative_to": t.relative_to} if t.relative_to else {}),
            **({"expressed_in": t.expressed_in} if t.expressed_in else {}),
            **({"axes": list(t.axes)} if t.axes else {}),
            **({"coordinates": t.coordinates} if t.coordinates else {}),
            **({"joints": list(t.joints)} if t.joints else {}),
            **({"damping_ratio": t.damping_ratio, "damping": DAMPING_BY_RATIO} if t.damping_ratio else {}),
        })
    return Manifest(
        name=spec.name,
        dof=spec.dof,
        joints=[{"name": j, "type": ty, "unit": u, "lower": None if c else lo, "upper": None if c else hi,
                 "effort": ef, "velocity": ve}
                for j, ty, c, u, lo, hi, ef, ve in zip(spec.joint_names, spec.joint_types, spec.continuous,
                                                       joint_units, spec.lower.tolist(), spec.upper.tolist(),
                                                       spec.effort.tolist(), spec.velocity.tolist())],
        locked_joints=spec.locked_joints,
        gravity=spec.gravity.tolist(),
        q0=spec.q0.tolist(),
        tasks=tasks,
        default_gains={"K": K.tolist(), "D": D.tolist()},
        layout="matrices are column-major; every entry point returns 0 on success",
        status_codes={code: {"value": v, "meaning": m.replace("<ROBOT>_", "")}
                      for code, (v, m) in status.CONTROLLER.items()},
        sigma_min_default=SIGMA_MIN_DEFAULT,
        entry_points=[
            EntryPointInfo(name=e.name, c_name=f"{spec.name}_{e.name}", doc=e.doc,
                           inputs=[Port(p.name, _shape(p.expr), p.doc) for p in e.inputs],
                           outputs=[Port(p.name, _shape(p.expr), p.doc) for p in e.outputs],
                           work=_work(f), batch=e.batch, guarded=e.guard is not None)
            for e, f in zip(entries, kernels)
        ],
        observer=observer,
        sources=sources,
        examples=[EXAMPLE],
        library=library_name(spec.name),
        versions={"fndgen": __version__, **toolchain.versions()},
        inputs=spec.input_hashes(),
    )


def library_name(name: str) -> str:
    return f"lib{name}.so"


def generate(spec: RobotSpec, entries: list[EntryPoint], observer: ObserverKernels,
             outdir: Path) -> tuple[Manifest, dict]:
    """Write the C sources, headers, CMakeLists.txt and the example into `outdir`; return the
    manifest (not written: the pipeline writes it once, with the QP part) and the template context."""
    outdir.mkdir(parents=True, exist_ok=True)
    kernels = [_kernel(spec, e) for e in entries]
    sources = [_casadi_sources(f"{spec.name}_{e.name}", [f], outdir) for e, f in zip(entries, kernels)]
    observer_functions = _observer_functions(spec, observer)
    ctx = context(spec, entries, kernels, observer_functions)
    templating.write(outdir / f"{spec.name}.h", "controller/robot.h.in", ctx)
    templating.write(outdir / f"{spec.name}.c", "controller/robot.c.in", ctx)
    sources.append(f"{spec.name}.c")
    sources.append(_casadi_sources(f"{spec.name}_observer_kernels", observer_functions, outdir))
    templating.write(outdir / f"{spec.name}_observer.h", "observer/observer.h.in", ctx)
    templating.write(outdir / f"{spec.name}_observer.c", "observer/observer.c.in", ctx)
    sources.append(f"{spec.name}_observer.c")
    ctx["sources"] = sources
    templating.write(outdir / "CMakeLists.txt", "controller/CMakeLists.txt.in", ctx)
    (outdir / "examples").mkdir(exist_ok=True)
    templating.write(outdir / EXAMPLE, "controller/closed_loop.c.in", ctx)
    return _manifest(spec, entries, kernels, sources, _observer_manifest(spec, observer_functions)), ctx


def library(outdir: Path, manifest: Manifest, optimisation: str | None = None) -> toolchain.Artefact:
    """The shared library behind the Python callables; `optimisation` (e.g. "-O0" for tests) overrides
    the per-file choice of `optimisation_flag`."""
    cc = toolchain.compiler("c")
    flags = {s: [*toolchain.C_FLAGS, optimisation or toolchain.optimisation_flag(outdir / s)] for s in manifest.sources}
    return toolchain.shared_library(manifest.library, [([cc, *f, "-I", str(outdir)], outdir / s)
                                                       for s, f in flags.items()],
                                    "the controller library", extra=repr(flags))
