"""``workbench read URL NAME...``: read variables by C access path from a target.

``URL`` is ``elf://PATH`` (the image's initial values), ``sim://`` (the bundled simulated robot,
whose ELF and map the target names itself) or any link URL the bridge understands, with
``--elf``. Any node can be read: a struct prints as a tree, an array as a list. Paths may
follow pointers on the target: ``'p->x'``, ``'*p'``, ``'(*p).x'``, ``'p[3]'``.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from firmware_bridge.api import LinkTarget
from firmware_bridge.schemes import open_target
from workbench.acquire.session import Session
from workbench.introspect.program import IntrospectError

from .cmd_vars import load_program
from .common import UserError, print_json


def add_target_arguments(
    parser: argparse.ArgumentParser,
    force_help: str = "go on even if the target's build-id differs from the ELF's",
) -> None:
    parser.add_argument(
        "url",
        help="target: elf://PATH, sim://, socket://HOST:PORT, gdb://HOST:PORT or a serial port",
    )
    parser.add_argument("--elf", help="ELF of the running firmware (not needed for elf:// or sim://)")
    parser.add_argument("--map", dest="map_path", help="GNU ld map file of the same build")
    parser.add_argument("--force", action="store_true", help=force_help)
    parser.add_argument("--timeout", type=float, default=1.0, help="request timeout (s)")


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("read", help="read variables by name from a target")
    add_target_arguments(parser)
    parser.add_argument("names", nargs="+", metavar="NAME", help="C access path, e.g. g.legs[1].kp")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--max-elements", type=int, default=256, help="array elements shown")
    parser.set_defaults(func=run)


def open_session(args: argparse.Namespace) -> tuple[LinkTarget, Session]:
    target = open_target(args.url, timeout=args.timeout, map_path=args.map_path, elf=args.elf)
    elf = args.elf or target.elf_path
    map_path = args.map_path or target.map_path
    if elf is None:
        target.close()
        raise UserError(f"{args.url}: give the firmware's ELF with --elf")
    try:
        program = load_program(str(elf), str(map_path) if map_path else None)
        return target, Session(program, target, force=args.force)
    except (IntrospectError, UserError) as exc:
        target.close()
        raise UserError(str(exc)) from None


def run(args: argparse.Namespace) -> int:
    target, session = open_session(args)
    with target:
        results: dict[str, Any] = {}
        nodes = {}
        for name in args.names:
            try:
                nodes[name] = session.resolve(name)  # reads the pointers the path follows
                results[name] = session.read_node(nodes[name], args.max_elements)
            except IntrospectError as exc:
                raise UserError(str(exc)) from None
        if args.json:
            print_json(results)
            return 0
        for name, value in results.items():
            if isinstance(value, dict | list):
                print(f"{name} = {json.dumps(value, indent=2)}")
            else:
                print(f"{name} = {session.format(nodes[name], value)}")
    return 0
