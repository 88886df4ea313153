"""Locate the pip wheels' headers and libraries, and compile C/C++ with them."""

from __future__ import annotations

import functools
import importlib.metadata
import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from .errors import FndgenError

#: Distributions whose exact versions key every cache (pyproject pins them).
PINNED_DISTRIBUTIONS = ("pin", "libpinocchio", "casadi", "cmeel-eigen", "cmeel-boost", "cmeel-urdfdom")


def versions() -> dict[str, str]:
    """Installed versions of the distributions the bridge and the generated code depend on."""
    out = {}
    for name in PINNED_DISTRIBUTIONS:
        try:
            out[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            out[name] = "missing"
    return out


@functools.lru_cache(maxsize=None)
def cmeel_prefix() -> Path:
    """The `cmeel.prefix` folder of the environment (libpinocchio, eigen, urdfdom, boost)."""
    import pinocchio

    for parent in Path(pinocchio.__file__).resolve().parents:
        if parent.name == "cmeel.prefix":
            return parent
    for entry in sys.path:
        candidate = Path(entry) / "cmeel.prefix"
        if (candidate / "include" / "pinocchio").is_dir():
            return candidate
    raise FndgenError("cannot find the cmeel.prefix folder of the pin/libpinocchio wheels")


@functools.lru_cache(maxsize=None)
def casadi_dir() -> Path:
    import casadi

    return Path(casadi.__file__).resolve().parent


def compiler(kind: str) -> str:
    """`cc` or `c++`: honours $CC / $CXX, else gcc / g++."""
    env, default = {"c": ("CC", "gcc"), "c++": ("CXX", "g++")}[kind]
    exe = os.environ.get(env, default)
    if shutil.which(exe) is None:
        raise FndgenError(f"no {kind} compiler found (looked for '{exe}'; set ${env})")
    return exe


def bridge_flags() -> tuple[list[str], list[str]]:
    """Compile and link flags for a C++ program on Pinocchio<casadi::SX>."""
    prefix, cas = cmeel_prefix(), casadi_dir()
    cflags = [
        "-std=c++17", "-O1", "-fPIC", "-w",
        "-DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS",
        "-DBOOST_MPL_LIMIT_LIST_SIZE=30",
        "-DBOOST_MPL_LIMIT_VECTOR_SIZE=30",
        f"-I{cas / 'include'}",
        f"-I{prefix / 'include'}",
        f"-I{prefix / 'include' / 'urdfdom_headers'}",
        f"-I{prefix / 'include' / 'eigen3'}",
    ]
    libdirs = [cas, prefix / "lib"]
    ldflags = [f"-L{d}" for d in libdirs] + [f"-Wl,-rpath,{d}" for d in libdirs]
    ldflags += ["-lcasadi", "-lpinocchio_parsers", "-lpinocchio_default"]
    return cflags, ldflags


def run(cmd: list[str], what: str, cwd: Path | None = None) -> None:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout).strip().splitlines()[-20:]
        raise FndgenError(f"{what} failed: " + " | ".join(tail))


def compile_parallel(jobs: list[tuple[list[str], str]], workers: int | None = None, progress=None) -> None:
    """Run compile commands concurrently (one per core); `progress(what)` after each."""
    workers = workers or max(1, min(len(jobs), os.cpu_count() or 1))

    def one(job):
        cmd, what = job
        run(cmd, what)
        if progress:
            progress(what)

    with ThreadPoolExecutor(workers) as pool:
        for fut in [pool.submit(one, j) for j in jobs]:
            fut.result()


def build_shared_library(commands: list[tuple[list[str], Path]], target: Path, what: str, progress=None) -> Path:
    """Compile each (compiler command, source) into a private object folder, one process per core,
    longest source first, then link them into `target`, replaced atomically."""
    objdir = target.parent / f".obj-{target.name}-{os.getpid()}"
    objdir.mkdir(parents=True, exist_ok=True)
    try:
        ordered = sorted(commands, key=lambda c: -Path(c[1]).stat().st_size)
        objects = [objdir / f"{k:03d}_{Path(src).stem}.o" for k, (_, src) in enumerate(ordered)]
        compile_parallel([([*cmd, "-c", str(src), "-o", str(obj)], f"compiling {Path(src).name}")
                          for (cmd, src), obj in zip(ordered, objects)], progress=progress)
        tmp = target.with_name(target.name + f".tmp{os.getpid()}")
        run([compiler("c"), "-shared", *map(str, objects), "-o", str(tmp), "-lm"], f"linking {what}")
        os.replace(tmp, target)
    finally:
        shutil.rmtree(objdir, ignore_errors=True)
    return target
