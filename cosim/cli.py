"""The `cosim` command line. Each sub-command lives in its own module under cosim.commands."""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys

from cosim.errors import UserError

# Each module defines register(subparsers) and sets a `func(args) -> int` default on its parser.
COMMAND_MODULES = (
    "cosim.commands.bench",
    "cosim.commands.spy",
    "cosim.commands.lcmlog",
    "cosim.commands.run",
    "cosim.commands.nodes",
    "cosim.commands.replay",
    "cosim.commands.world_files",
    "cosim.commands.experiment",
    "cosim.commands.fmu",
)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2, as argparse does, but without the usage dump
        sys.stderr.write(f"cosim: error: {message}\n")
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="cosim", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        code = int(args.func(args) or 0)
        sys.stdout.flush()  # a reader that went away shows here, not in the flush at exit
        return code
    except UserError as err:
        sys.stderr.write(f"cosim {args.command}: error: {err}\n")
        return 2
    except KeyboardInterrupt:
        sys.stderr.write(f"cosim {args.command}: interrupted\n")
        return 130
    except BrokenPipeError:  # the reader went away (`cosim ... | head`): end quietly, as a command killed by SIGPIPE
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # the flush at exit has nowhere to fail
        return 128 + signal.SIGPIPE


if __name__ == "__main__":
    sys.exit(main())
