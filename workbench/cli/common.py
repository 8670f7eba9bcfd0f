"""Helpers shared by the subcommands: the user-error type, JSON output, a target's parts,
Ctrl-C as a flag for the commands that follow a target until the user stops them."""

from __future__ import annotations

import contextlib
import json
import signal
import sys
import threading
from collections.abc import Iterator
from typing import Any, TypeVar

from firmware_bridge.api import LinkTarget

Part = TypeVar("Part")


class UserError(Exception):
    """A mistake of the user's (bad argument, unknown name): reported in one line, exit 1."""


def print_json(value: Any) -> None:
    json.dump(value, sys.stdout, indent=2, sort_keys=False)
    sys.stdout.write("\n")


def require_part(target: LinkTarget, part: Part | None, what: str) -> Part:
    """``part`` of ``target``, or a ``UserError`` saying the link does not offer ``what``."""
    if part is None:
        raise UserError(f"{target.url}: no {what} over this link (memory access only: read "
                        "and write work)")
    return part


@contextlib.contextmanager
def ctrl_c_flag() -> Iterator[threading.Event]:
    """Ctrl-C sets the event instead of raising ``KeyboardInterrupt`` wherever the main thread
    happens to be: raised inside a lock or a queue's wait of the link, it left them held, and
    closing the link then waited for ever. Off the main thread nothing sets the event."""
    pressed = threading.Event()
    if threading.current_thread() is not threading.main_thread():
        yield pressed
        return
    previous = signal.signal(signal.SIGINT, lambda _signum, _frame: pressed.set())
    try:
        yield pressed
    finally:
        signal.signal(signal.SIGINT, previous)
