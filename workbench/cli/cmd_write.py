"""``workbench write URL NAME=VALUE...``: write variables by C access path, verified by read-back.

Values are parsed by the variable's type (decimal, hex ``0x``, binary ``0b``, float, enum name,
``true``/``false``, a string for a ``char`` array). Every value is checked before the first
write, so one bad value means nothing is written; read-only variables are refused. A path
may follow pointers (``'p->x=3'``); the object behind it is refused when it lives in a
read-only section or has a ``const`` type.
"""

from __future__ import annotations

import argparse
from typing import Any

from workbench.introspect.program import IntrospectError
from workbench.introspect.values import Codec, ValueInputError, encode_string

from .cmd_read import add_target_arguments, open_session
from .common import UserError


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("write", help="write variables by name on a target")
    add_target_arguments(parser)
    parser.add_argument("assignments", nargs="+", metavar="NAME=VALUE")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    pairs = []
    for item in args.assignments:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise UserError(f"{item!r} is not NAME=VALUE")
        pairs.append((name.strip(), value))
    target, session = open_session(args)
    with target:
        try:
            # Check every value first: a bad one must stop the whole command before any write.
            nodes = []
            for name, value in pairs:
                node = session.resolve(name)  # pointers on the path are read once, here
                if Codec.leaf_kind(node.type) != "other":
                    session.codec.parse(node.type, value, node.bit_size)
                elif node.type.strip().kind == "array" and node.size:
                    encode_string(value.strip("\"'"), node.size)
                nodes.append(node)
            for (name, value), node in zip(pairs, nodes, strict=True):
                back = session.write_node(node, value)
                shown = value if isinstance(back, bytes) else session.format(node, back)
                print(f"{name} = {shown}")
        except ValueInputError as exc:
            raise UserError(f"{exc}; nothing was written") from None
        except IntrospectError as exc:
            raise UserError(str(exc)) from None
    return 0
