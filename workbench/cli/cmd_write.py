"""``workbench write URL NAME=VALUE...``: write variables by C access path, verified by read-back.

Values are parsed by the variable's type (decimal, hex ``0x``, binary ``0b``, float, enum name,
``true``/``false``, a string for a ``char`` array). Every value is checked before the first
write, so one bad value means nothing is written; read-only variables are refused, so are NaN
and infinities (unless ``--allow-nonfinite``) and enum values that name no enumerator (unless
``--force``). A value the type cannot hold exactly (``1e-50`` into a ``float``) and a write into
a variable that backs a registered parameter get one warning line each on stderr. A path may
follow pointers (``'p->x=3'``); the object behind it is refused when it lives in a read-only
section or has a ``const`` type.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from workbench.introspect.program import IntrospectError

from .cmd_read import add_target_arguments, open_session
from .common import UserError


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("write", help="write variables by name on a target")
    add_target_arguments(
        parser,
        force_help="go on even if the target's build-id differs from the ELF's, and write enum "
        "values that name no enumerator",
    )
    parser.add_argument("--allow-nonfinite", action="store_true",
                        help="let NaN and infinities into floating-point variables")
    parser.add_argument("assignments", nargs="+", metavar="NAME=VALUE")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    pairs = []
    for item in args.assignments:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise UserError(f"{item!r} is not NAME=VALUE")
        pairs.append((name.strip(), value))
    allow_nonfinite = getattr(args, "allow_nonfinite", False)
    target, session = open_session(args)
    with target:
        # Check every value first: a bad one must stop the whole command before any write.
        nodes = []
        refusals = []
        for name, value in pairs:
            try:
                node = session.resolve(name)  # pointers on the path are read once, here
                checked = session.check(node, value, allow_nonfinite=allow_nonfinite,
                                        force=args.force)
            except IntrospectError as exc:
                refusals.append(str(exc))
                continue
            for line in checked.warnings:
                print(f"workbench: warning: {line}", file=sys.stderr)
            nodes.append(node)
        if refusals:
            for line in refusals[:-1]:
                print(f"workbench: error: {line}", file=sys.stderr)
            raise UserError(refusals[-1] + (" (nothing was written)" if len(pairs) > 1 else ""))
        try:
            for (name, value), node in zip(pairs, nodes, strict=True):
                back = session.write_node(node, value, allow_nonfinite=allow_nonfinite,
                                          force=args.force)
                shown = value if isinstance(back, bytes) else session.format(node, back)
                print(f"{name} = {shown}")
        except IntrospectError as exc:
            raise UserError(str(exc)) from None
    return 0
