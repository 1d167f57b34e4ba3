"""``optional-include``: include a Markdown file if it exists, else a placeholder.

The developer guide is ``docs/develop.md``, written by the project's lead; until it
exists the page says so instead of failing the build (``-W``). When present it is parsed
as MyST Markdown in place, headings included.
"""

from __future__ import annotations

from pathlib import Path

from docutils import nodes
from docutils.parsers.rst import Directive, directives
from docutils.statemachine import StringList


class OptionalInclude(Directive):
    required_arguments = 1
    option_spec = {"placeholder": directives.unchanged}

    def run(self):
        env = self.state.document.settings.env
        rel, path = env.relfn2path(self.arguments[0])
        path = Path(path)
        # noted present or absent: the page is read again when the file appears or changes
        env.note_dependency(rel)
        if not path.is_file():
            text = self.options.get("placeholder") or f"{self.arguments[0]} is not written yet."
            return [nodes.paragraph(text=text)]
        lines = path.read_text(encoding="utf-8").splitlines()
        container = nodes.section()
        container.document = self.state.document
        self.state.nested_parse(StringList(lines, source=str(path)), 0, container,
                                match_titles=True)
        return container.children


def setup(app):
    app.add_directive("optional-include", OptionalInclude)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
