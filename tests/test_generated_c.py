"""The emitted C: strict C99, libm only, no heap; builds are byte-for-byte reproducible."""

import json
import subprocess

import pytest

from conftest import ROBOTS, ROOT

FORBIDDEN = {"malloc", "calloc", "realloc", "free"}


def _files(folder):
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file() and p.suffix != ".so")


@pytest.mark.parametrize("robot", ROBOTS)
def test_rebuild_reproduces_committed_generated_folder(robot, built):
    committed, fresh = ROOT / "generated" / robot, built(robot)
    manifest = json.loads((fresh / "manifest.json").read_text())
    expected = sorted(manifest["sources"] + [s[:-2] + ".h" for s in manifest["sources"]] + manifest["examples"] +
                      ["CMakeLists.txt", "manifest.json"])
    assert _files(fresh) == expected
    assert _files(committed) == expected
    for name in expected:
        assert (fresh / name).read_bytes() == (committed / name).read_bytes(), f"{robot}/{name} differs"


LIBM = {"sqrt", "sin", "cos", "sincos", "tan", "asin", "acos", "atan", "atan2", "fabs", "exp", "log", "pow",
        "floor", "ceil", "fmax", "fmin"}  # gcc may fuse sin+cos into libm's sincos


def test_generated_c_is_strict_c99_without_heap(tmp_path):
    """Every source compiles with -std=c99 -Wall -Wextra -Wpedantic -Werror; linked together they need
    nothing but libm."""
    folder = ROOT / "generated" / "planar6"
    manifest = json.loads((folder / "manifest.json").read_text())
    objects = []
    for source in manifest["sources"]:
        obj = tmp_path / (source[:-2] + ".o")
        subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O1", "-I", str(folder),
                        "-c", str(folder / source), "-o", str(obj)], check=True, capture_output=True, text=True)
        objects.append(str(obj))
    combined = tmp_path / "all.o"
    subprocess.run(["ld", "-r", "-o", str(combined), *objects], check=True)
    symbols = subprocess.run(["nm", "-u", str(combined)], check=True, capture_output=True, text=True).stdout
    undefined = {line.split()[-1] for line in symbols.splitlines() if line.strip()}
    assert not undefined & FORBIDDEN
    assert undefined <= LIBM, undefined - LIBM
