"""``workbench vars ELF``: list every variable with static storage of a firmware image.

Without ``--flat`` one line (or JSON object) per variable: name, address, size, type, section
and storage. With ``--flat`` one entry per leaf (scalar, enum, pointer or bitfield) with its C
access path, arrays expanded up to ``--max-elements`` elements each. ``--filter`` searches at
any depth (``workbench.introspect.search``): a variable whose name matches is listed as above,
and so is every member or element whose path matches (``kp`` finds ``balance_state.pid[0].kp``),
as an entry with its ``path``; with ``--flat`` the leaves of every match. Addresses are the
ELF's link-time addresses. A broken map file only produces a warning on stderr.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import sys
from typing import Any

from workbench.introspect.program import IntrospectError, Node, Program
from workbench.introspect.search import search
from workbench.introspect.symbols import Variable

from .common import UserError


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser("vars", help="list the variables of an ELF file")
    parser.add_argument("elf", help="firmware ELF file with DWARF debug info")
    parser.add_argument("--map", dest="map_path", help="GNU ld map file of the same build")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument("--flat", action="store_true", help="one entry per leaf, not per variable")
    parser.add_argument("--filter", help="only variables, members and elements whose name or "
                        "path matches, at any depth (glob or substring)")
    parser.add_argument("--max-elements", type=int, default=256,
                        help="array elements listed per array with --flat (default 256)")
    parser.add_argument("--no-cache", action="store_true", help="neither use nor write the cache")
    parser.set_defaults(func=run)


def load_program(elf: str, map_path: str | None, use_cache: bool = True) -> Program:
    try:
        program = Program.load(elf, map_path=map_path, use_cache=use_cache)
    except IntrospectError as exc:
        raise UserError(str(exc)) from None
    for warning in program.warnings:
        print(f"workbench: warning: {warning}", file=sys.stderr)
    return program


def matches(name: str, pattern: str | None) -> bool:
    if not pattern:
        return True
    if any(c in pattern for c in "*?["):
        return fnmatch.fnmatchcase(name, pattern)
    return pattern in name


def variable_record(
    program: Program, var: Variable, summary: tuple[str, int | None, bool] | None = None
) -> dict[str, Any]:
    """One variable's entry; ``summary`` is its ``Program.type_summaries`` entry, if known."""
    if summary is None:
        ctype = program.type_of(var)
        summary = (ctype.spell(), ctype.byte_size, ctype.is_read_only)
    spelled, size, type_read_only = summary
    return {
        "name": var.name,
        "address": var.address,
        "size": size,
        "type": spelled,
        "section": var.section,
        "storage": var.storage,
        "read_only": var.read_only or type_read_only,
        "region": var.region,
        "object": var.input_object,
        "unit": var.unit,
    }


def leaf_record(node: Node) -> dict[str, Any]:
    return {
        "path": node.path,
        "address": node.address,
        "size": node.size,
        "type": node.type.spell(),
        "bit_offset": node.bit_offset,
        "bit_size": node.bit_size,
        "section": node.variable.section,
    }


def _filtered(program: Program, args: argparse.Namespace) -> list[dict[str, Any]]:
    """The records of every match of ``--filter``: variables by name (as without a filter,
    with the same glob-or-substring test) and members or elements at any depth."""
    records: list[dict[str, Any]] = []
    by_name = set()
    for var in program.variables:
        if matches(var.name, args.filter):
            by_name.add(var.name)
            if args.flat:
                records.extend(leaf_record(leaf) for leaf in
                               program.leaves(program.node(var), args.max_elements))
            else:
                records.append(variable_record(program, var))
    for node in search(program, args.filter, args.max_elements, descend_into_matches=False):
        if node.path == node.variable.name:
            continue  # a whole variable: listed above by the same name test
        if node.variable.name in by_name and args.flat:
            continue  # its leaves are listed already
        if args.flat:
            records.extend(leaf_record(leaf) for leaf in program.leaves(node, args.max_elements))
        else:
            records.append(leaf_record(node))
    return records


_SCALARS = frozenset({str, int, bool, type(None)})
_ITEM, _KEY = "\x01", "\x02"  # never in the C encoder's output: it escapes control characters


def json_text(records: list[dict[str, Any]]) -> str:
    """``json.dumps(records, indent=2)`` to the byte, several times faster for a list of flat
    records: with ``indent`` the json module encodes in Python, value by value, so this lets
    its C encoder write the compact form with separators that cannot occur inside it, and
    turns those into the indented layout."""
    scalar = _SCALARS.__contains__
    flat = bool(records) and all(
        record and all(map(scalar, map(type, record.values()))) for record in records
    )
    if not flat:
        return json.dumps(records, indent=2)
    text = json.dumps(records, separators=(_ITEM, _KEY))
    body = text[2:-2]  # without the outer "[{" and "}]"
    body = body.replace("}" + _ITEM + "{", "\n  },\n  {\n    ")
    body = body.replace(_ITEM, ",\n    ").replace(_KEY, ": ")
    return "[\n  {\n    " + body + "\n  }\n]"


def run(args: argparse.Namespace) -> int:
    if args.max_elements < 0:
        raise UserError("--max-elements must be 0 or more")
    program = load_program(args.elf, args.map_path, use_cache=not args.no_cache)
    try:
        if args.filter:
            records = _filtered(program, args)
        elif args.flat:
            records = [
                leaf_record(leaf)
                for var in program.variables
                for leaf in program.leaves(program.node(var), args.max_elements)
            ]
        else:
            records = [variable_record(program, var, summary) for var, summary in
                       zip(program.variables, program.type_summaries(), strict=True)]
    except IntrospectError as exc:
        raise UserError(str(exc)) from None
    if args.json:
        # One write of the whole text: print_json's json.dump writes piece by piece, which
        # takes seconds for a listing of thousands of variables (the text is the same).
        sys.stdout.write(json_text(records) + "\n")
        return 0
    for r in records:
        address = "-" if r["address"] is None else f"0x{r['address']:0{program.address_size * 2}x}"
        name = r.get("path") or r["name"]
        extra = f":{r['bit_offset']}+{r['bit_size']}" if r.get("bit_size") is not None else ""
        print(f"{address}{extra}  {r['size'] if r['size'] is not None else '?':>6}  "
              f"{r['section'] or '-':<10}  {r['type']}  {name}")
    return 0
