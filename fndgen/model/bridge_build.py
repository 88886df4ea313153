"""Compile (once per environment, cached) and run the C++ Pinocchio-on-CasADi bridge."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from fndgen import toolchain

SOURCE_DIR = Path(__file__).parent / "bridge"
UNITS = ("crba.cpp", "coriolis.cpp", "aba.cpp", "aba_scaled.cpp", "kinematics.cpp", "gravity.cpp", "energy.cpp",
         "com.cpp", "jacobians.cpp", "main.cpp")


def artefact() -> toolchain.Artefact:
    """The bridge executable: one object per Pinocchio algorithm, linked with casadi and libpinocchio;
    keyed by every bridge source and header."""
    cxx = toolchain.compiler("c++")
    cflags, ldflags = toolchain.bridge_flags()
    return toolchain.Artefact("fndgen_bridge", [([cxx, *cflags], SOURCE_DIR / u) for u in UNITS], ([cxx], ldflags),
                              "the bridge", inputs=sorted(SOURCE_DIR.glob("*.[ch]pp")), extra=repr((cflags, ldflags)),
                              cache_objects=True)


def _say(message: str) -> None:
    print(f"fndgen: {message}", file=sys.stderr, flush=True)


def bridge_executable() -> Path:
    """Path of the compiled bridge; compiles it on first use (a few minutes, two cores)."""
    start = time.monotonic()
    built = []

    def announce():
        _say(f"compiling the Pinocchio-on-CasADi bridge once for this environment "
             f"({len(UNITS)} translation units, a few minutes) ...")

    def progress(what, done, total):
        built.append(what)
        _say(f"  [{done}/{total}] {what.split(' ')[-1]} ({time.monotonic() - start:.0f} s)")

    exe = artefact().cached("bridge", progress, announce)
    if built:
        _say(f"bridge ready ({time.monotonic() - start:.0f} s)")
    return exe
