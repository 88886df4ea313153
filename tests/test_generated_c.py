"""The emitted C: strict C99, libm only, no heap; builds are byte-for-byte reproducible."""

import json
import subprocess

import pytest

from conftest import ROBOTS, ROOT

FORBIDDEN = {"malloc", "calloc", "realloc", "free"}


@pytest.mark.parametrize("robot", ROBOTS)
def test_rebuild_reproduces_committed_generated_folder(robot, built):
    committed, fresh = ROOT / "generated" / robot, built(robot)
    manifest = json.loads((fresh / "manifest.json").read_text())
    expected = sorted(manifest["sources"] + [s[:-2] + ".h" for s in manifest["sources"]] +
                      ["CMakeLists.txt", "manifest.json"])
    assert sorted(p.name for p in committed.iterdir() if p.suffix != ".so") == expected
    for name in expected:
        assert (fresh / name).read_bytes() == (committed / name).read_bytes(), f"{robot}/{name} differs"


def test_generated_c_is_strict_c99_without_heap(tmp_path):
    folder = ROOT / "generated" / "planar6"
    manifest = json.loads((folder / "manifest.json").read_text())
    for source in manifest["sources"]:
        obj = tmp_path / (source[:-2] + ".o")
        subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-O1", "-I", str(folder), "-c",
                        str(folder / source), "-o", str(obj)], check=True, capture_output=True, text=True)
        symbols = subprocess.run(["nm", "-u", str(obj)], check=True, capture_output=True, text=True).stdout
        undefined = {line.split()[-1] for line in symbols.splitlines() if line.strip()}
        assert not undefined & FORBIDDEN, (source, undefined & FORBIDDEN)
        libc_but_not_libm = undefined - {"sqrt", "sin", "cos", "atan2", "fabs", "tan", "exp", "log", "pow",
                                         "asin", "acos", "atan", "floor", "ceil", "fmax", "fmin",
                                         "sincos"}  # gcc fuses sin+cos into libm sincos
        assert not libc_but_not_libm, (source, libc_but_not_libm)
