"""Compile (once per environment, cached) and run the C++ Pinocchio-on-CasADi bridge."""

from __future__ import annotations

import fcntl
import hashlib
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

from . import toolchain

SOURCE_DIR = Path(__file__).parent / "bridge"
UNITS = ("crba.cpp", "coriolis.cpp", "aba.cpp", "aba_scaled.cpp", "kinematics.cpp", "gravity.cpp", "com.cpp",
         "jacobians.cpp", "main.cpp")


def cache_root() -> Path:
    root = os.environ.get("FNDGEN_CACHE_DIR")
    if root:
        return Path(root)
    return Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "fndgen"


def cache_key() -> str:
    """Hash of the bridge sources, the exact wheel versions, the compiler and the Python ABI."""
    h = hashlib.sha256()
    for path in sorted(SOURCE_DIR.glob("*.[ch]pp")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    h.update(repr(sorted(toolchain.versions().items())).encode())
    h.update(toolchain.compiler("c++").encode())
    h.update(sys.version.encode())
    return h.hexdigest()[:16]


def _say(message: str) -> None:
    print(f"fndgen: {message}", file=sys.stderr, flush=True)


def bridge_executable() -> Path:
    """Path of the compiled bridge; compiles it on first use (a few minutes, two cores)."""
    target_dir = cache_root() / f"bridge-{cache_key()}"
    exe = target_dir / "fndgen_bridge"
    if exe.exists():
        return exe
    cache_root().mkdir(parents=True, exist_ok=True)
    with open(cache_root() / "bridge.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if exe.exists():
            return exe
        _build(target_dir)
    return exe


def _build(target_dir: Path) -> None:
    cxx = toolchain.compiler("c++")
    cflags, ldflags = toolchain.bridge_flags()
    start = time.monotonic()
    _say(f"compiling the Pinocchio-on-CasADi bridge once for this environment "
         f"({len(UNITS)} translation units, a few minutes) ...")
    work = Path(tempfile.mkdtemp(prefix="bridge-", dir=cache_root()))
    try:
        objects = [work / (u.replace(".cpp", ".o")) for u in UNITS]
        jobs = [([cxx, *cflags, "-c", str(SOURCE_DIR / u), "-o", str(o)], f"compiling bridge/{u}")
                for u, o in zip(UNITS, objects)]
        done = []

        def progress(what):
            done.append(what)
            _say(f"  [{len(done)}/{len(UNITS)}] {what.split('/')[-1]} "
                 f"({time.monotonic() - start:.0f} s)")

        toolchain.compile_parallel(jobs, progress=progress)
        toolchain.run([cxx, *map(str, objects), "-o", str(work / "fndgen_bridge"), *ldflags],
                      "linking the bridge")
        for o in objects:
            o.unlink()
        os.replace(work, target_dir)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    _say(f"bridge ready ({time.monotonic() - start:.0f} s)")
