"""Pieces every subcommand shares: the parser, config files with ``--set`` overrides, JSON output."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Any, TypeVar

from rvq.config import from_mapping, load_toml, merge, parse_overrides
from rvq.errors import ConfigError
from rvq.files import finite_json

T = TypeVar("T")


class Parser(argparse.ArgumentParser):
    """argparse with rvq's one-line usage error: ``rvq: error: MESSAGE (PROG --help)``, exit code 2.

    argparse's own ``error`` prints the usage block first, so a bad flag reads differently from
    every other bad input. Subcommand parsers are of the same class: ``add_subparsers`` makes
    its parsers of the parent's type.
    """

    def parse_known_args(self, args=None, namespace=None):
        namespace, extras = super().parse_known_args(args, namespace)
        # a subcommand's parser returns first: the deepest one names the --help to read
        if not hasattr(namespace, "usage_prog"):
            namespace.usage_prog = self.prog
        return namespace, extras

    def parse_args(self, args=None, namespace=None):
        namespace, extras = self.parse_known_args(args, namespace)
        if extras:  # argparse finds them only at the top, but they belong to the subcommand
            self.error(f"unrecognized arguments: {' '.join(extras)}", namespace.usage_prog)
        return namespace

    def error(self, message: str, prog: str | None = None):
        self.exit(2, f"rvq: error: {' '.join(message.splitlines())} ({prog or self.prog} --help)\n")


def add_config_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--config", type=Path, help="a TOML file of configuration values")
    parser.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                        help="override one configuration value (repeatable), e.g. --set rvq.alpha=0.3 (the agent's "
                             "parameters sit under its kind); 'rvq config show TASK' lists every key")


def resolve_config(cls: type[T], args: argparse.Namespace, explicit: dict[str, Any]) -> T:
    """Defaults < ``--config`` file < explicit flags < ``--set`` overrides."""
    data: dict[str, Any] = load_toml(args.config) if getattr(args, "config", None) else {}
    data = merge(data, {k: v for k, v in explicit.items() if v is not None})
    data = merge(data, parse_overrides(getattr(args, "overrides", [])))
    return from_mapping(cls, data)


def print_json(payload: Any) -> None:
    """Strict JSON on stdout: NaN and infinities as null, never the ``Infinity`` other parsers refuse."""
    json.dump(finite_json(payload), sys.stdout, indent=2, allow_nan=False)
    sys.stdout.write("\n")


def folder_arg(text: str) -> Path:
    """An ``--out`` value: argparse's Path("") is ".", the current folder, which nobody means by an empty path."""
    if not text.strip():
        raise argparse.ArgumentTypeError("must name a folder, got an empty path")
    return Path(text)


def working_dir_importable() -> None:
    """Modules in the working directory importable, as ``python -m`` makes them, before an env id's MODULE is imported.

    The ``rvq`` script's folder is the one Python puts first on ``sys.path``, so without this
    ``gym:MODULE:ID`` would find a module of the user's only under ``PYTHONPATH=.``. Seeds'
    processes are spawned with the parent's ``sys.path``, so they import it too.
    """
    here = os.getcwd()
    if here not in sys.path:
        sys.path.insert(0, here)


MAX_WORKERS = 1024
"""The most processes a command starts: each is a whole Python with its imports, so more than this is a typo."""


def check_workers(value: int | None, flag: str = "--workers", minimum: int = 0) -> None:
    if value is not None and value < minimum:
        what = "non-negative (0: every core)" if minimum == 0 else f"at least {minimum}"
        raise ConfigError(f"{flag} must be {what}, got {value}")
    if value is not None and value > MAX_WORKERS:
        raise ConfigError(f"{flag} must be at most {MAX_WORKERS} (MAX_WORKERS), got {value}: give 0 for every core")
