"""``workbench gui [URL | FILE.mcap]``: the desktop window (also what ``workbench`` alone opens,
on sim://), or a recording opened offline.

Qt is imported only when the window is started, so the other subcommands work without it.
Without ``--fresh`` (or ``--session FILE``) the last session comes back: its target (unless a
URL is given), watch list, plots, layout and window size. ``--screenshot PNG --quit-after
SECONDS`` saves a capture of the whole window (or of one dock
with ``--screenshot-dock``) after that time and exits, for the docs and for smoke tests.
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from .common import UserError

DOCKS = ("commands", "tree", "watch", "log", "robot")


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("gui", help="open the workbench window")
    add_arguments(parser)
    parser.set_defaults(func=run)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("url", nargs="?", help="target: sim:// (default), hil:// (the Cortex-M "
                        "build under QEMU driving the body), socket://HOST:PORT, or a serial "
                        "device; or a recording (FILE.mcap) to open offline")
    parser.add_argument("--elf", help="ELF of the running firmware (not needed for sim://)")
    parser.add_argument("--map", dest="map_path", help="GNU ld map file of the same build")
    parser.add_argument("--baud", type=int, help="serial baud rate (default 1000000)")
    parser.add_argument("--session", help="open this session file (JSON)")
    parser.add_argument("--fresh", action="store_true",
                        help="start afresh: do not restore the last session (its watch list, "
                             "plots, layout and target)")
    parser.add_argument("--last", action="store_true",
                        help="restore the last session (the default; kept for old scripts)")
    parser.add_argument("--log-level", choices=("debug", "info", "warning", "error"),
                        help="log priority shown and set on the firmware")
    parser.add_argument("--watch", action="append", default=[], metavar="PATH",
                        help="add a variable to the watch list (repeatable)")
    parser.add_argument("--expand", action="append", default=[], metavar="PATH",
                        help="expand a variable in the tree (repeatable)")
    parser.add_argument("--live", action="store_true", help="turn on the tree's live refresh")
    parser.add_argument("--screenshot", metavar="PNG", help="save a capture (needs --quit-after)")
    parser.add_argument("--screenshot-dock", choices=DOCKS,
                        help="capture only this dock instead of the whole window")
    parser.add_argument("--quit-after", type=float, metavar="SECONDS",
                        help="close the window after this many seconds")


def run(args: argparse.Namespace) -> int:
    if args.screenshot and args.quit_after is None:
        raise UserError("--screenshot needs --quit-after SECONDS (when to take it)")
    if args.quit_after is not None and args.quit_after < 0:
        raise UserError("--quit-after must not be negative")
    if args.session is not None and not Path(args.session).is_file():
        raise UserError(f"session file {args.session} does not exist")
    if args.fresh and (args.last or args.session):
        raise UserError("--fresh starts without a session: not with --last or --session")
    if args.url and args.url.lower().endswith(".mcap"):
        if not Path(args.url).is_file():
            raise UserError(f"recording {args.url} does not exist")
        from workbench.gui.app import run_recording
        return run_recording(args.url, screenshot=args.screenshot, quit_after=args.quit_after)
    try:
        from workbench.gui.app import GuiOptions
        from workbench.gui.app import run as run_gui
    except ImportError as exc:
        raise UserError(f"the window needs PySide6 ({exc}); install it with "
                        "`pip install PySide6-Essentials`") from None
    options = GuiOptions(
        url=args.url, elf=args.elf, map_path=args.map_path, baudrate=args.baud,
        session=args.session, restore_last=not args.fresh, screenshot=args.screenshot,
        screenshot_dock=args.screenshot_dock, quit_after=args.quit_after,
        expand=list(args.expand), watch=list(args.watch), log_level=args.log_level,
        live=args.live,
    )
    return run_gui(options)
