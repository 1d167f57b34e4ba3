"""The command-line reference, generated from ``twodof.cli.build_parser()``.

``.. twodof-cli::`` renders every command and sub-command of the parser the ``twodof``
program itself runs: usage, description, and each option with its metavar, choices and
default (argparse's own help text, with its ``%(default)s`` expanded by the same
formatter ``--help`` uses). Nothing is copied by hand, so the page cannot drift from the
program. Each command gets a label ``cli-<command>`` (``cli-log-convert`` for a
sub-command) for ``{ref}`` links from the guide.
"""

from __future__ import annotations

import argparse

from docutils import nodes
from docutils.parsers.rst import Directive


def _subcommands(parser: argparse.ArgumentParser):
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            helps = {a.dest: a.help for a in action._choices_actions}
            for name, sub in action.choices.items():
                yield name, sub, helps.get(name, "")


def _option_help(parser, action) -> str:
    formatter = parser._get_formatter()
    text = formatter._get_help_string(action) if action.help else ""
    if not text:
        return ""
    return formatter._expand_help(action) if "%" in text else text


def _description(text: str | None) -> list[nodes.Node]:
    """The first block is prose (argparse filled it); later blocks were laid out by hand
    (a legend, a column table) and stay literal."""
    if not text:
        return []
    out = []
    for i, block in enumerate(text.strip("\n").split("\n\n")):
        if i == 0 or not any(line.startswith(" ") for line in block.splitlines()[1:]) \
                and "  " not in block:
            out.append(nodes.paragraph(text=" ".join(block.split())))
        else:
            out.append(nodes.literal_block(text=block))
    return out


def _options(parser) -> nodes.Node | None:
    items = []
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        if action.help == argparse.SUPPRESS:
            continue
        formatter = parser._get_formatter()
        if action.option_strings:
            term_text = formatter._format_action_invocation(action)
        else:
            term_text = action.metavar or action.dest
        item = nodes.definition_list_item()
        term = nodes.term()
        term += nodes.literal(text=term_text)
        item += term
        body = nodes.definition()
        helptext = _option_help(parser, action)
        if helptext:
            body += nodes.paragraph(text=helptext)
        if action.choices and not isinstance(action.choices, dict):
            body += nodes.paragraph(text="choices: " + ", ".join(map(str, action.choices)))
        item += body
        items.append(item)
    if not items:
        return None
    dl = nodes.definition_list(classes=["cli-options"])
    dl.extend(items)
    return dl


class CliReference(Directive):
    has_content = False

    def _section(self, env, docname, path: list[str], parser, helpline: str):
        ident = "cli-" + "-".join(path[1:]) if len(path) > 1 else "cli-twodof"
        title = " ".join(path)
        sec = nodes.section(ids=[ident], names=[ident])
        sec += nodes.title(text=title)
        if helpline:
            sec += nodes.paragraph(text=helpline[0].upper() + helpline[1:] + ".")
        sec += nodes.literal_block(text=parser.format_usage().strip())
        sec.extend(_description(parser.description))
        opts = _options(parser)
        if opts is not None:
            sec += opts
        if parser.epilog:
            sec.extend(_description(parser.epilog))
        std = env.get_domain("std")
        std.labels[ident] = (docname, ident, title)
        std.anonlabels[ident] = (docname, ident)
        for name, sub, helpline2 in _subcommands(parser):
            sec += self._section(env, docname, path + [name], sub, helpline2)
        return sec

    def run(self):
        from twodof.cli import build_parser
        env = self.state.document.settings.env
        parser = build_parser()
        parser.prog = "twodof"
        out = []
        # the top-level program once, then each command as a section of its own
        top = nodes.section(ids=["cli-twodof"], names=["cli-twodof"])
        top += nodes.title(text="twodof")
        top += nodes.literal_block(text=parser.format_usage().strip())
        top.extend(_description(parser.description))
        top.extend(_description(parser.epilog))
        out.append(top)
        for name, sub, helpline in _subcommands(parser):
            out.append(self._section(env, env.docname, ["twodof", name], sub, helpline))
        return out


def setup(app):
    app.add_directive("twodof-cli", CliReference)
    return {"version": "1", "parallel_read_safe": True, "parallel_write_safe": True}
