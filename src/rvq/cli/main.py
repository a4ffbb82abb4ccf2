"""Entry point of the ``rvq`` command: dispatches subcommands and reports user errors as one line."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from rvq import __version__
from rvq.cli.common import Parser
from rvq.errors import RvqError, operation_of, os_failure


def build_parser() -> argparse.ArgumentParser:
    from rvq.cli import (baseline, bench, compile_kernels, config_show, funcmax, plot, reproduce, scaling, suite, sweep,
                         train, transfer, watch)

    parser = Parser(prog="rvq", description="Real-valued Q-learning and cooperative robot learning.")
    parser.add_argument("--version", action="version", version=f"rvq {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module in (reproduce, suite, funcmax, train, plot, watch, transfer, scaling, sweep, baseline, bench, compile_kernels,
                   config_show):
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from rvq.runs.signals import terminations_interrupt

    try:
        # kill PID and a closed terminal stop any command as Ctrl-C does, so what it writes aside is removed
        with terminations_interrupt():
            return int(args.handler(args) or 0)
    except RvqError as exc:
        print(f"rvq: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # the reader of our output went away (| head); nothing left to tell it
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print("rvq: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:
        # what the system refused where no step named its operation
        print(f"rvq: error: {os_failure(exc, operation_of(exc), exc.filename or 'a file')}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
