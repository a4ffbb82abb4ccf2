"""Pieces every subcommand shares: config files with ``--set`` overrides, JSON output."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, TypeVar

from rvq.config import from_mapping, load_toml, merge, parse_overrides

T = TypeVar("T")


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
    json.dump(payload, sys.stdout, indent=2)
    sys.stdout.write("\n")
