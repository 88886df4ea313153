"""The one renderer of every emitted C, header and CMake file: Jinja2
templates filled from one plain context (dicts, lists, numbers, strings) that an emitter builds.

An emitter declares its files as data, a list of `Template` (template, output) pairs, and `render_templates`
writes them in one loop; `sources` reads the compiled .c outputs off such a list.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import jinja2

TEMPLATES = Path(__file__).parent / "templates"


def _c_doubles(values) -> str:
    """A C initialiser of doubles that round-trips every value (Python's repr)."""
    return "{" + ", ".join(repr(float(v)) for v in values) + "}"


def _c_ints(values) -> str:
    return "{" + ", ".join(str(int(v)) for v in values) + "}"


class Templates:
    """The templates of one folder, all rendered with the same options and filters."""

    def __init__(self, folder: Path):
        self.env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(folder)), undefined=jinja2.StrictUndefined,
                                      keep_trailing_newline=True, trim_blocks=True, lstrip_blocks=True,
                                      autoescape=False)
        self.env.filters.update(c_doubles=_c_doubles, c_ints=_c_ints)

    def render(self, template: str, context: dict) -> str:
        return self.env.get_template(template).render(context)


_CODEGEN = Templates(TEMPLATES)


def render(template: str, context: dict) -> str:
    return _CODEGEN.render(template, context)


@dataclass(frozen=True)
class Template:
    """One emitted file: `template` rendered into `output` (relative to the build folder); `compiled` when
    `output` is a source of the library."""
    template: str
    output: str
    compiled: bool = False


def render_templates(outdir: Path, templates, context: dict) -> None:
    """Every `Template` of `templates` rendered from `context` into `outdir`."""
    for t in templates:
        path = Path(outdir) / t.output
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(render(t.template, context))


def sources(files) -> list[str]:
    """The compiled outputs of a file list (`Template`s and other emitted files with `output`, `compiled`)."""
    return [f.output for f in files if f.compiled]
