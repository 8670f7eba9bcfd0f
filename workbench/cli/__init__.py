"""The ``workbench`` command: one subcommand per module of this package.

Each subcommand module offers ``register(subparsers)``, which adds its parser and sets
``func`` to a callable taking the parsed arguments and returning an exit code. User errors
(unreachable target, unknown variable, bad value) end in one clear line on stderr and a
non-zero exit, never a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from firmware_bridge.errors import TargetError
from workbench import __version__

from .common import UserError

# Order here is the order of ``workbench --help``.
SUBCOMMAND_MODULES = (
    "info",
    "params",
    "log",
    "vars",
    "read",
    "write",
    "capture",
    "qemu",
    "gui",
    "sim",
    "tune",
    "experiment",
)


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The parser of every subcommand, or of ``only`` (imports only its module: fast start)."""
    parser = argparse.ArgumentParser(
        prog="workbench",
        description="Firmware debugger and tuning workbench for robots.",
    )
    parser.add_argument("--version", action="version", version=f"workbench {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in SUBCOMMAND_MODULES:
        if only is not None and name != only:
            continue
        module = importlib.import_module(f"{__name__}.cmd_{name}")
        module.register(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    arguments = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(arguments[0] if arguments and arguments[0] in SUBCOMMAND_MODULES
                          else None)
    # `workbench` alone opens the window: the last session, or the simulated robot.
    args = parser.parse_args(arguments or ["gui"])
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (UserError, TargetError, OSError) as exc:
        print(f"workbench: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
