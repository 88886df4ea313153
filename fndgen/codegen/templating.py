"""The one renderer of every emitted C, header and CMake file: the Jinja2 templates of
fndgen/templates/, each filled from one plain context (dicts, lists, numbers, strings) that
codegen.py or qp.py builds from the spec, the entry points and the QP patterns."""

from __future__ import annotations

from pathlib import Path

import jinja2

TEMPLATES = Path(__file__).parent / "templates"


def _c_doubles(values) -> str:
    """A C initialiser of doubles that round-trips every value (Python's repr)."""
    return "{" + ", ".join(repr(float(v)) for v in values) + "}"


def _c_ints(values) -> str:
    return "{" + ", ".join(str(int(v)) for v in values) + "}"


_ENV = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), undefined=jinja2.StrictUndefined,
                          keep_trailing_newline=True, trim_blocks=True, lstrip_blocks=True, autoescape=False)
_ENV.filters.update(c_doubles=_c_doubles, c_ints=_c_ints)


def render(template: str, context: dict) -> str:
    return _ENV.get_template(template).render(context)


def write(path: Path, template: str, context: dict) -> None:
    path.write_text(render(template, context))
