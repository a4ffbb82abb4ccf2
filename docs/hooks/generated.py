"""The guide's generated reference: a page's marker line becomes what the code prints today.

``<!-- rvq:config-show -->`` becomes every task's ``rvq config show TASK`` (the config dataclasses'
fields and docstrings), ``<!-- rvq:cli-help -->`` every command's ``--help``; so neither page can
drift from the code. MkDocs runs this file as a hook (mkdocs.yml); ``markdown_for`` is the same text
for a test.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import re
import textwrap

MARKER = re.compile(r"^<!-- rvq:([a-z-]+) -->$", re.M)
HELP_WIDTH = "80"  # argparse wraps help to the terminal's width: fixed, so the page is the same from any terminal


def config_show() -> str:
    from rvq.cli import config_show as show

    blocks = []
    for task in show.TASKS:
        text = "\n".join(wrapped(line) for line in show.lines(task))
        blocks.append(f"## `rvq config show {task}`\n\n```text\n{text}\n```\n")
    return "\n".join(blocks)


def wrapped(line: str) -> str:
    # a key's docstring prints as one line, indented: wrapped here to the page's width, as a terminal would
    if not line.startswith("    "):
        return line
    return textwrap.fill(line.strip(), int(HELP_WIDTH), initial_indent="    ", subsequent_indent="    ",
                         break_long_words=False, break_on_hyphens=False)


def subcommands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    # argparse lists a parser's subcommands only on its subparsers action, which it keeps in _actions
    found: dict[str, argparse.ArgumentParser] = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            found.update(action.choices)
    return found


def cli_help() -> str:
    from rvq.cli.main import build_parser

    def helps(words: list[str], parser: argparse.ArgumentParser) -> list[tuple[str, str]]:
        out = [(" ".join(words), parser.format_help())]
        for name, sub in subcommands(parser).items():
            out += helps([*words, name], sub)
        return out

    previous = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = HELP_WIDTH
    try:
        pages = helps(["rvq"], build_parser())
    finally:
        if previous is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = previous
    return "\n".join(f"## `{words}`\n\n```text\n{text.rstrip()}\n```\n" for words, text in pages)


GENERATORS = {"config-show": config_show, "cli-help": cli_help}


def markdown_for(markdown: str, where: str) -> str:
    def fill(match: re.Match) -> str:
        name = match.group(1)
        if name not in GENERATORS:
            raise ValueError(f"{where}: unknown generated block '{name}' (known: {', '.join(GENERATORS)})")
        with contextlib.redirect_stdout(io.StringIO()):  # nothing a generator prints reaches the build log
            return GENERATORS[name]()

    return MARKER.sub(fill, markdown)


def on_page_markdown(markdown: str, page, config, files) -> str:
    from mkdocs.exceptions import PluginError

    try:
        return markdown_for(markdown, page.file.src_uri)
    except ValueError as exc:
        raise PluginError(str(exc)) from exc
