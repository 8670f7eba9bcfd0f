"""Helpers shared by the subcommands: the user-error type and JSON output."""

from __future__ import annotations

import json
import sys
from typing import Any


class UserError(Exception):
    """A mistake of the user's (bad argument, unknown name): reported in one line, exit 1."""


def print_json(value: Any) -> None:
    json.dump(value, sys.stdout, indent=2, sort_keys=False)
    sys.stdout.write("\n")
