"""Helpers shared by the subcommands: the user-error type, JSON output, a target's parts."""

from __future__ import annotations

import json
import sys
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
