"""C programs of the tests: compile a build's sources once per session and link test mains against them."""

import json
import subprocess
import tempfile
from pathlib import Path

from fndgen import toolchain

C_TESTS = Path(__file__).parent / "c"


def run(cmd, **kw):
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    assert proc.returncode == 0, f"{cmd[0]} failed:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


def sources(folder):
    return [folder / s for s in json.loads((folder / "manifest.json").read_text())["sources"]]


_objects = {}


def objects(folder, flags):
    """The folder's C sources compiled with `flags`, once per session, one compiler per core."""
    key = (str(folder), tuple(flags))
    if key not in _objects:
        out = Path(tempfile.mkdtemp(prefix="objs-"))
        objs = [out / (src.stem + ".o") for src in sources(folder)]
        toolchain.compile_parallel([(["gcc", "-std=c99", *flags, f"-I{folder}", "-c", str(src), "-o", str(o)],
                                     f"compiling {src.name}") for src, o in zip(sources(folder), objs)])
        _objects[key] = objs
    return _objects[key]


def build_program(tmp, name, main_c, folders, flags=(), defines=()):
    exe = tmp / name
    objs = [o for f in folders for o in objects(f, flags)]
    run(["gcc", "-std=c99", *flags, *defines, *[f"-I{f}" for f in folders], main_c, *objs, "-o", exe, "-lm",
         "-lpthread"])
    return exe


def robot_macros(name, n):
    return [f'-DROBOT_HEADER="{name}.h"', f"-DROBOT={name}", f"-DROBOT_UPPER={name.upper()}", f"-DNDOF={n}"]
