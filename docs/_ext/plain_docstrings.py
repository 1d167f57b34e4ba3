"""Docstrings are written in plain text with the dissertation's notation, to be read by
``help()`` in a terminal as much as on this site: |S(jω)|, ‖S‖∞, δF*, a a* + ρ c c*.
In reStructuredText ``|x|`` is a substitution and ``c*`` opens an emphasis, so this hook
escapes both before numpydoc and docutils see a docstring:

- every ``|`` outside inline literals (````x````, ```x```) and outside literal blocks;
- every ``*`` there (the conjugate p*(s) = p(−s), ``data/*.toml``), except on a numpydoc
  parameter line (``*args : ...``, which numpydoc escapes itself): the docstrings use no
  reST emphasis;
- an ``_`` that ends a word (``r_`` in ``r_<joint>``), which reST reads as a link.

Nothing else changes, so a docstring may still use reST where it wants to.
"""

from __future__ import annotations

import re

_LITERAL = re.compile(r"(``.+?``|`[^`]+`)")
_PARAM_LINE = re.compile(r"^\s*\*{1,2}\w+\s*(:|,|$)")
_TRAILING_UNDERSCORE = re.compile(r"(?<=\w)_(?![\w`])")


def _escape(text: str) -> str:
    parts = _LITERAL.split(text)
    for i in range(0, len(parts), 2):          # even parts are outside literals
        p = parts[i].replace("|", r"\|").replace("*", r"\*")
        parts[i] = _TRAILING_UNDERSCORE.sub(r"\_", p)
    return "".join(parts)


def escape_lines(lines: list[str]) -> list[str]:
    out, literal_indent = [], None
    for i, line in enumerate(lines):
        stripped = line.strip()
        indent = len(line) - len(line.lstrip())
        if literal_indent is not None:
            if stripped and indent <= literal_indent:
                literal_indent = None
            else:
                out.append(line)
                continue
        if stripped.startswith(">>>") or stripped.startswith("..."):
            out.append(line)        # doctest lines are code
            continue
        out.append(line if _PARAM_LINE.match(line) else _escape(line))
        if stripped.endswith("::") and not stripped.startswith(".."):
            literal_indent = indent
        elif stripped.startswith(".. code") or stripped.startswith(".. math"):
            literal_indent = indent
    return out


def _process(app, what, name, obj, options, lines):
    lines[:] = escape_lines(lines)


def setup(app):
    app.connect("autodoc-process-docstring", _process, priority=100)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
