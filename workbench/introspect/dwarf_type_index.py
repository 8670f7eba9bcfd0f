"""The index of struct, union and enum definitions at the top level of every unit.

It completes a ``struct foo;`` declaration from another unit's definition. It is built only
when an incomplete type is first met, by the same byte-level walk as the variable scan
(subtrees jumped over by ``DW_AT_sibling``), so it costs about one cold scan, once; the result,
``TypeDefinitions``, maps (kind, tag name) to the DIE offset and byte size of each definition.
Malformed input raises ``DwarfFormatError``.
"""

from __future__ import annotations

import struct

from .dwarf_forms import (
    AGGREGATE_KINDS,
    AT_BYTE_SIZE,
    AT_DECLARATION,
    AT_NAME,
    AT_SIBLING,
    Abbrev,
    DebugSections,
    DwarfFormatError,
    _uleb,
)
from .dwarf_units import (
    _SIBLING_ONLY,
    _needs_slow_skip,
    _read_attrs,
    _read_attrs_unit_die,
    _skip,
    _Unit,
    _units,
)

# (kind, tag name) -> [(DIE offset, byte size)] of every complete definition at unit level.
TypeDefinitions = dict[tuple[str, str], list[tuple[int, int | None]]]


def scan_type_definitions(sections: DebugSections) -> TypeDefinitions:
    """Every named struct, union and enum *defined* at the top level of a unit.

    This is the index that completes a ``struct foo;`` declaration from another unit. It is
    built only when an incomplete type is first met, by the same byte-level walk as ``scan``
    (subtrees jumped over by ``DW_AT_sibling``), so it costs about one cold scan, once.
    """
    try:
        definitions: TypeDefinitions = {}
        for unit, pos, unit_end, abbrevs in _units(sections):
            _scan_unit_types(unit, sections.info, pos, unit_end, abbrevs, definitions)
        return definitions
    except DwarfFormatError:
        raise
    except (IndexError, struct.error, KeyError, ValueError, OverflowError) as exc:
        raise DwarfFormatError(f"malformed DWARF: {type(exc).__name__}: {exc}") from None


def _scan_unit_types(
    unit: _Unit,
    data: bytes,
    pos: int,
    end: int,
    abbrevs: dict[int, Abbrev],
    definitions: TypeDefinitions,
) -> None:
    depth = 0  # 1: children of the unit DIE, the only level searched
    slow = {code: _needs_slow_skip(a) for code, a in abbrevs.items()}
    while pos < end:
        die_offset = pos
        code, pos = _uleb(data, pos)
        if code == 0:
            depth -= 1
            if depth <= 0:
                return
            continue
        abbrev = abbrevs.get(code)
        if abbrev is None:
            raise DwarfFormatError(f"unknown abbreviation {code} at 0x{die_offset:x}")
        if depth == 0:
            pos = _read_attrs_unit_die(unit, data, pos, abbrev)[1]
            if not abbrev.has_children:
                return
            depth = 1
            continue
        kind = AGGREGATE_KINDS.get(abbrev.tag) if depth == 1 else None
        if kind is not None or (depth == 1 and abbrev.has_children and abbrev.has_sibling):
            attrs, after = _read_attrs(unit, data, pos, abbrev)
            name = attrs.get(AT_NAME)
            if kind is not None and isinstance(name, str) and not attrs.get(AT_DECLARATION):
                size = attrs.get(AT_BYTE_SIZE)
                entry = (die_offset, size if isinstance(size, int) else None)
                definitions.setdefault((kind, name), []).append(entry)
            sibling = attrs.get(AT_SIBLING)
            if abbrev.has_children and isinstance(sibling, int) and after <= sibling <= end:
                pos = sibling
                continue
            pos = after
        elif slow[code]:
            pos = _read_attrs(unit, data, pos, abbrev, _SIBLING_ONLY)[1]
        else:
            pos = _skip(data, pos, abbrev.skip)
        if abbrev.has_children:
            depth += 1
