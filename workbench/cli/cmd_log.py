"""``workbench log URL [--level LEVEL] [--seconds S]``: follow the firmware's log messages.

Sets the firmware's log level (messages below it are not even sent), then prints each
message with the host's wall-clock time and the firmware's time (control cycle times cycle
period) until S seconds have passed or Ctrl-C.
"""

from __future__ import annotations

import argparse
import sys
import time
from datetime import datetime

from firmware_bridge.protocol import LogLevel, LogMessage
from firmware_bridge.schemes import open_target

from .common import UserError, ctrl_c_flag, require_part

_LEVEL_NAMES = [level.name.lower() for level in LogLevel]


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("log", help="print the firmware's log messages")
    parser.add_argument("url", help="sim://, socket://HOST:PORT or a serial device")
    parser.add_argument(
        "--level", default="info", help=f"lowest level shown: {', '.join(_LEVEL_NAMES)}"
    )
    parser.add_argument(
        "--seconds", type=float, default=None, help="stop after S seconds (default: Ctrl-C)"
    )
    parser.add_argument(
        "--timeout", type=float, default=1.0, help="seconds to wait for each reply (default 1)"
    )
    parser.set_defaults(func=run)


def format_message(message: LogMessage, cycle_period_us: int, received: float) -> str:
    level = message.level.name if isinstance(message.level, LogLevel) else str(message.level)
    wall = datetime.fromtimestamp(received).strftime("%H:%M:%S.%f")[:-3]
    firmware_s = message.cycle * cycle_period_us / 1e6
    return f"{wall}  {firmware_s:10.2f} s  {level:<7}  {message.text}"


def run(args: argparse.Namespace) -> int:
    try:
        level = LogLevel.parse(args.level)
    except ValueError as exc:
        raise UserError(str(exc)) from None
    if args.seconds is not None and args.seconds < 0:
        raise UserError("--seconds must not be negative")
    with open_target(args.url, timeout=args.timeout) as target:
        firmware_log = require_part(target, target.log, "firmware log")
        hello = require_part(target, target.hello, "handshake")
        period = hello.cycle_period_us
        with firmware_log.subscribe() as messages:
            firmware_log.set_level(level)
            until = "Ctrl-C" if args.seconds is None else f"{args.seconds:g} s"
            print(
                f"following the log of {hello.firmware_name} at {args.url}, level "
                f"{level.name.lower()} and above, until {until}",
                file=sys.stderr,
                flush=True,
            )
            deadline = None if args.seconds is None else time.monotonic() + args.seconds
            with ctrl_c_flag() as pressed:
                while not pressed.is_set() and (deadline is None or time.monotonic() < deadline):
                    wait = 0.2 if deadline is None else min(0.2, deadline - time.monotonic())
                    item = messages.get(timeout=max(0.0, wait))
                    # Messages the firmware sent before it took the new level are
                    # still in flight; the user asked not to see them.
                    if isinstance(item, LogMessage) and int(item.level) >= level:
                        print(format_message(item, period, time.time()), flush=True)
                    elif not target.alive:
                        firmware_log.set_level(level)  # raises the LinkError that ended the link
        sys.stdout.flush()
    return 0
