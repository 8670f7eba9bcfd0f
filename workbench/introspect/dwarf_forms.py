"""The byte-level vocabulary of DWARF that the fast scanners share: codes, forms, abbreviations.

Tag, attribute and form codes (DWARF 5, section 7.5), the size of every fixed form, the skip-plan
kinds of the variable-sized ones, LEB128 and C-string decoding, the ``DebugSections`` bytes
the scanners read, and the parser of a unit's abbreviation table, which turns each abbreviation
into an ``Abbrev`` with a compact skip plan (runs of fixed-size forms merged into one byte
count). Nothing here walks DIEs; ``dwarf_units`` and the scanners build on it. Malformed input
raises ``DwarfFormatError``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import NamedTuple


class DwarfFormatError(ValueError):
    """The DWARF data is malformed or uses a construct this scanner cannot read."""


# Tags and attributes this scanner cares about (DWARF 5, section 7.5).
TAG_COMPILE_UNIT = 0x11
TAG_PARTIAL_UNIT = 0x3C
TAG_VARIABLE = 0x34
TAG_SUBPROGRAM = 0x2E
TAG_LEXICAL_BLOCK = 0x0B
TAG_CLASS = 0x02
TAG_ENUMERATION = 0x04
TAG_STRUCTURE = 0x13
TAG_UNION = 0x17
TAG_MEMBER = 0x0D
TAG_NAMESPACE = 0x39
TAG_IMPORTED_DECLARATION = 0x08
TAG_IMPORTED_MODULE = 0x3A

# Kinds of aggregate a declaration ``struct foo;`` can name, by tag (class counts as struct).
AGGREGATE_KINDS = {TAG_STRUCTURE: "struct", TAG_CLASS: "struct", TAG_UNION: "union",
                   TAG_ENUMERATION: "enum"}

AT_SIBLING = 0x01
AT_LOCATION = 0x02
AT_NAME = 0x03
AT_EXTERNAL = 0x3F
AT_DECLARATION = 0x3C
AT_SPECIFICATION = 0x47
AT_ABSTRACT_ORIGIN = 0x31
AT_TYPE = 0x49
AT_STR_OFFSETS_BASE = 0x72
AT_ADDR_BASE = 0x73
AT_GNU_ADDR_BASE = 0x2133
AT_CONST_VALUE = 0x1C
AT_BYTE_SIZE = 0x0B
AT_LANGUAGE = 0x13
AT_IMPORT = 0x18
AT_LINKAGE_NAME = 0x6E
AT_MIPS_LINKAGE_NAME = 0x2007

# DW_LANG_* of C++ (C_plus_plus, _03, _11, _14, _17, _20): units whose class bodies are read,
# since only C++ declares static data members (and member functions with statics) inside them.
CPP_LANGUAGES = frozenset({0x04, 0x19, 0x1A, 0x21, 0x2A, 0x2B})

_WANTED = frozenset(
    {
        AT_SIBLING,
        AT_LOCATION,
        AT_NAME,
        AT_EXTERNAL,
        AT_DECLARATION,
        AT_SPECIFICATION,
        AT_ABSTRACT_ORIGIN,
        AT_TYPE,
        AT_STR_OFFSETS_BASE,
        AT_ADDR_BASE,
        AT_GNU_ADDR_BASE,
        AT_CONST_VALUE,
        AT_BYTE_SIZE,
        AT_LANGUAGE,
        AT_IMPORT,
        AT_LINKAGE_NAME,
        AT_MIPS_LINKAGE_NAME,
    }
)


# Variable-length form kinds in a skip plan (negative, so that non-negative numbers are byte runs).
_K_ULEB = -1
_K_STRING = -2
_K_BLOCK_ULEB = -3
_K_BLOCK1 = -4
_K_BLOCK2 = -5
_K_BLOCK4 = -6
_K_INDIRECT = -7

_VARIABLE_FORMS = {
    0x03: _K_BLOCK2,
    0x04: _K_BLOCK4,
    0x08: _K_STRING,
    0x09: _K_BLOCK_ULEB,
    0x0A: _K_BLOCK1,
    0x0D: _K_ULEB,  # sdata: same byte structure as ULEB
    0x0F: _K_ULEB,
    0x15: _K_ULEB,
    0x16: _K_INDIRECT,
    0x18: _K_BLOCK_ULEB,
    0x1A: _K_ULEB,
    0x1B: _K_ULEB,
    0x22: _K_ULEB,
    0x23: _K_ULEB,
    0x1F01: _K_ULEB,
    0x1F02: _K_ULEB,
}


def _fixed_form_size(form: int, address_size: int, offset_size: int, version: int) -> int | None:
    """Byte size of a fixed-size form in this unit, or None if the form is variable-sized."""
    if form == 0x01:
        return address_size
    if form == 0x10:  # ref_addr: an address in DWARF 2, an offset later
        return address_size if version <= 2 else offset_size
    if form in (0x0E, 0x17, 0x1D, 0x1F, 0x1F20, 0x1F21):
        return offset_size
    return _CONSTANT_SIZES.get(form)


_CONSTANT_SIZES = {
    0x05: 2, 0x06: 4, 0x07: 8, 0x0B: 1, 0x0C: 1, 0x11: 1, 0x12: 2, 0x13: 4, 0x14: 8,
    0x19: 0, 0x1C: 4, 0x1E: 16, 0x20: 8, 0x21: 0, 0x24: 8, 0x25: 1, 0x26: 2, 0x27: 3,
    0x28: 4, 0x29: 1, 0x2A: 2, 0x2B: 3, 0x2C: 4,
}  # fmt: skip


class Abbrev(NamedTuple):
    tag: int
    has_children: bool
    attrs: tuple[tuple[int, int, int], ...]  # (attribute, form, implicit constant)
    skip: tuple[int, ...]  # merged skip plan
    has_sibling: bool
    # Attribute-reading plans by the id of the (module-level) set of attributes wanted.
    plans: dict[int, tuple[tuple[int | None, int, int, bool], ...]]



@dataclass
class DebugSections:
    """The raw bytes of the DWARF sections the scanner reads (absent sections are empty)."""

    info: bytes
    abbrev: bytes
    str: bytes = b""
    line_str: bytes = b""
    str_offsets: bytes = b""
    addr: bytes = b""
    little_endian: bool = True
    # Parsed abbreviation tables by (offset, address size, offset size, version), shared by the
    # scans and the DIE reader over the same sections.
    abbrev_tables: dict[tuple[int, int, int, int], dict[int, Abbrev]] = field(
        default_factory=dict, compare=False, repr=False)


def _uleb(data: bytes, pos: int) -> tuple[int, int]:
    result = 0
    shift = 0
    while True:
        byte = data[pos]
        pos += 1
        result |= (byte & 0x7F) << shift
        if byte < 0x80:
            return result, pos
        shift += 7


def _sleb(data: bytes, pos: int) -> tuple[int, int]:
    result = 0
    shift = 0
    while True:
        byte = data[pos]
        pos += 1
        result |= (byte & 0x7F) << shift
        shift += 7
        if byte < 0x80:
            if byte & 0x40:
                result -= 1 << shift
            return result, pos


def _cstring(data: bytes, pos: int) -> tuple[str, int]:
    end = data.index(0, pos)
    return data[pos:end].decode("utf-8", "replace"), end + 1


def _parse_abbrevs(
    data: bytes, offset: int, address_size: int, offset_size: int, version: int
) -> dict[int, Abbrev]:
    table: dict[int, Abbrev] = {}
    pos = offset
    while True:
        code, pos = _uleb(data, pos)
        if code == 0:
            return table
        tag, pos = _uleb(data, pos)
        has_children = data[pos] != 0
        pos += 1
        attrs: list[tuple[int, int, int]] = []
        skip: list[int] = []
        has_sibling = False
        while True:
            attr, pos = _uleb(data, pos)
            form, pos = _uleb(data, pos)
            implicit = 0
            if form == 0x21:
                implicit, pos = _sleb(data, pos)
            if attr == 0 and form == 0:
                break
            attrs.append((attr, form, implicit))
            has_sibling = has_sibling or attr == AT_SIBLING
            size = _fixed_form_size(form, address_size, offset_size, version)
            if size is None:
                kind = _VARIABLE_FORMS.get(form)
                if kind is None:
                    raise DwarfFormatError(f"unknown DWARF form 0x{form:x} in abbreviation {code}")
                skip.append(kind)
            elif skip and skip[-1] >= 0:
                skip[-1] += size
            else:
                skip.append(size)
        table[code] = Abbrev(tag, has_children, tuple(attrs), tuple(skip), has_sibling, {})


