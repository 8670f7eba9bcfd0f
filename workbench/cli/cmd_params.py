"""``workbench params URL [NAME[=VALUE] ...] [--save]``: list, read and set firmware parameters.

Without names it lists every parameter with its type, value, range, default and unit. A bare
NAME prints the value; NAME=VALUE parses VALUE by the parameter's type and sets it, refusing
(before anything is sent) a value of the wrong kind, outside ``[min, max]``, or for a
read-only parameter. ``--save`` then writes the persistent parameters to storage.
"""

from __future__ import annotations

import argparse
import difflib
import math
from typing import Any

from firmware_bridge.api import Parameters
from firmware_bridge.params import ParamInfo, ParamType
from firmware_bridge.schemes import open_target

from .common import UserError, print_json, require_part

_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


def register(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser("params", help="list, read or set firmware parameters")
    parser.add_argument("url", help="sim://, socket://HOST:PORT or a serial device")
    parser.add_argument(
        "items", nargs="*", metavar="NAME[=VALUE]", help="parameter to read, or to set to VALUE"
    )
    parser.add_argument("--save", action="store_true", help="save parameters to storage after")
    parser.add_argument("--json", action="store_true", help="print JSON")
    parser.add_argument(
        "--timeout", type=float, default=1.0, help="seconds to wait for each reply (default 1)"
    )
    parser.set_defaults(func=run)


def parse_value(info: ParamInfo, text: str) -> bool | int | float:
    """VALUE as the parameter's type, checked against its range; ``UserError`` if unfit."""
    raw = text.strip()
    kind = info.type.name.lower()
    if info.type is ParamType.BOOL:
        if raw.lower() in _TRUE:
            return True
        if raw.lower() in _FALSE:
            return False
        raise UserError(f"{info.name}: {text!r} is not a boolean (true/false, 1/0, on/off)")
    if info.type is ParamType.F32:
        try:
            value: int | float = float(raw)
        except ValueError:
            raise UserError(f"{info.name}: {text!r} is not a number ({kind})") from None
        if not math.isfinite(value):
            raise UserError(f"{info.name}: {text!r} is not a finite number")
    else:
        try:
            value = int(raw, 0)
        except ValueError:
            raise UserError(f"{info.name}: {text!r} is not an integer ({kind})") from None
    if not info.minimum <= value <= info.maximum:
        raise UserError(
            f"{info.name}: {text} is outside its range [{_fmt(info.minimum)}, "
            f"{_fmt(info.maximum)}]{_unit(info)}"
        )
    return value


def _fmt(value: bool | int | float) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:.7g}"
    return str(value)


def _unit(info: ParamInfo) -> str:
    return f" {info.unit}" if info.unit else ""


def _lookup(by_name: dict[str, ParamInfo], name: str) -> ParamInfo:
    info = by_name.get(name)
    if info is None:
        close = difflib.get_close_matches(name, list(by_name), n=3)
        hint = f" (did you mean {', '.join(close)}?)" if close else ""
        raise UserError(f"no parameter named {name!r}{hint}")
    return info


def _as_json(info: ParamInfo) -> dict[str, Any]:
    return {
        "id": info.id,
        "name": info.name,
        "type": info.type.name.lower(),
        "value": info.value,
        "min": info.minimum,
        "max": info.maximum,
        "default": info.default,
        "unit": info.unit,
        "read_only": info.read_only,
        "persistent": info.persistent,
        "description": info.description,
    }


def _print_table(infos: list[ParamInfo]) -> None:
    header = ("id", "name", "type", "value", "min", "max", "default", "unit", "flags")
    rows = [
        (
            str(i.id), i.name, i.type.name.lower(), _fmt(i.value), _fmt(i.minimum),
            _fmt(i.maximum), _fmt(i.default), i.unit,
            ",".join(f for f, on in (("ro", i.read_only), ("saved", i.persistent)) if on),
        )
        for i in infos
    ]
    widths = [max(len(r[c]) for r in [header, *rows]) for c in range(len(header))]
    for row in [header, *rows]:
        print("  ".join(cell.ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip())


def _apply(params: Parameters, by_name: dict[str, ParamInfo], items: list[str]) -> dict[str, Any]:
    # Check every item before sending anything, so one typo does not leave half the set done.
    plan: list[tuple[ParamInfo, bool | int | float | None]] = []
    for item in items:
        name, sep, text = item.partition("=")
        info = _lookup(by_name, name.strip())
        if not sep:
            plan.append((info, None))
            continue
        if info.read_only:
            raise UserError(f"{info.name} is read-only")
        plan.append((info, parse_value(info, text)))
    results: dict[str, Any] = {}
    for info, value in plan:
        if value is None:
            results[info.name] = params.get(info.id)
        else:
            results[info.name] = params.set(info.id, value)
    return results


def run(args: argparse.Namespace) -> int:
    with open_target(args.url, timeout=args.timeout) as target:
        params = require_part(target, target.params, "parameters")
        infos = params.list()
        by_name = {info.name: info for info in infos}
        if not args.items:
            if args.save:
                params.save()
            if args.json:
                print_json([_as_json(info) for info in infos])
            else:
                _print_table(infos)
            return 0
        results = _apply(params, by_name, args.items)
        if args.save:
            params.save()
    if args.json:
        print_json(results)
    else:
        for name, value in results.items():
            print(f"{name} = {_fmt(value)}{_unit(by_name[name])}")
        if args.save:
            print("saved")
    return 0
