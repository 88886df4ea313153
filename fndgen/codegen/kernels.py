"""The CasADi side of the emitted C: each entry point (and the observer's init/step) as a CasADi function,
written by CasADi's code generator as `<base>.c/.h` with the work sizes the fixed-size wrappers need."""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from fndgen.laws import EntryPoint
from fndgen.model.spec import RobotSpec

#: Options of the generated kernels: double precision, one shared CSE pass per function.
FUNCTION_OPTIONS = {"cse": True}
CODEGEN_OPTIONS = {"with_header": True, "casadi_int": "int", "verbose": False}


def kernel(spec: RobotSpec, e: EntryPoint) -> ca.Function:
    """The CasADi function of entry point `e`: its outputs, then its guard (if any), densified."""
    outputs = e.outputs + ([e.guard] if e.guard is not None else [])
    return function(e.kernel_name(spec), [(p.name, p.expr) for p in e.inputs], [(p.name, p.expr) for p in outputs])


def function(name: str, inputs, outputs) -> ca.Function:
    """A kernel from (name, expression) pairs of inputs and outputs."""
    return ca.Function(name, [e for _, e in inputs], [ca.densify(e) for _, e in outputs],
                       [k for k, _ in inputs], [k for k, _ in outputs], FUNCTION_OPTIONS)


def work(f: ca.Function) -> dict:
    """The sizes of the arg, res, iw and w arrays a call of `f` needs."""
    return {"arg": f.sz_arg(), "res": f.sz_res(), "iw": f.sz_iw(), "w": f.sz_w()}


_PARAMS = re.compile(r"^((?:static |CASADI_SYMBOL_EXPORT )?[a-z_ ]+\*? ?[A-Za-z0-9_]+\(([^)]*)\) ?\{)$", re.M)


def mark_parameters_used(c_source: str) -> str:
    """CasADi leaves some parameters unused (iw, w, mem); mark them so -Wextra -Werror passes."""
    def add(match):
        names = [p.split()[-1].lstrip("*") for p in match.group(2).split(",") if p.strip() not in ("", "void")]
        return match.group(1) + ("\n  " + " ".join(f"(void){n};" for n in names) if names else "")
    return _PARAMS.sub(add, c_source)


@dataclass(frozen=True)
class KernelFile:
    """`<base>.c/.h` of `functions`, written by CasADi's code generator; a source of the library."""
    base: str
    functions: tuple
    compiled = True

    @property
    def output(self) -> str:
        return self.base + ".c"

    def write(self, outdir: Path) -> None:
        cg = ca.CodeGenerator(self.output, CODEGEN_OPTIONS)
        for f in self.functions:
            cg.add(f)
        cg.generate(str(outdir) + os.sep)
        path = outdir / self.output
        path.write_text(mark_parameters_used(path.read_text()))
