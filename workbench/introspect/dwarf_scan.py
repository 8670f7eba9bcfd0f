"""Fast scan of ``.debug_info`` for every variable with static storage, without a full DIE walk.

pyelftools builds a Python object per DIE, which costs tens of seconds on a large library; this
module reads the raw bytes itself instead. It parses each unit's abbreviation table once, turns
every abbreviation into a compact plan (runs of fixed-size forms are merged into one byte count),
and then visits only the DIEs that can hold a static variable: the unit's top level, the direct
children of functions and the lexical blocks inside them, and in C++ units namespaces and class
bodies (static members, member functions), with the qualified scope and linkage name of each.
Every other subtree is jumped over with ``DW_AT_sibling`` when the producer emitted it, reading
only that attribute (each abbreviation gets a plan that merges the attributes not wanted into
skips). The result is a flat list of ``RawVariable``
records plus the function names they need; types are left as DIE offsets for ``types.py`` to
resolve lazily. Malformed input raises ``DwarfFormatError``; the scan never loops, because every
step consumes at least one byte or leaves the unit.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator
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

OP_ADDR = 0x03
OP_ADDRX = 0xA1
OP_GNU_ADDR_INDEX = 0xFB
OP_CONSTX = 0xA2
OP_GNU_CONST_INDEX = 0xFC
OP_FORM_TLS_ADDRESS = 0x9B
OP_GNU_PUSH_TLS_ADDRESS = 0xE0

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


class RawVariable(NamedTuple):
    """One variable DIE as found by the scan; names and types are resolved later."""

    die_offset: int
    unit_index: int
    name: str | None
    type_offset: int | None  # absolute .debug_info offset, None if absent or unreadable
    address: int | None  # static address from DW_OP_addr / DW_OP_addrx, None if none
    storage: str  # "static", "none" (no location), "tls", "const" (DW_AT_const_value), "other"
    external: bool
    declaration: bool
    spec_offset: int | None  # DW_AT_specification or DW_AT_abstract_origin target
    function: str | None  # name of the enclosing function, for function-scope statics
    function_offset: int | None  # DIE offset of that function (to resolve an unnamed one)
    linkage: str | None = None  # DW_AT_linkage_name (the mangled symbol name), if any
    scope: str = ""  # enclosing namespaces and classes as DWARF nests them, "ns::Class"


@dataclass
class UnitInfo:
    offset: int
    version: int
    address_size: int
    name: str


@dataclass
class ScanResult:
    variables: list[RawVariable] = field(default_factory=list)
    units: list[UnitInfo] = field(default_factory=list)
    # Names of functions and declarations by DIE offset, to resolve specification/origin links.
    function_names: dict[int, str] = field(default_factory=dict)
    function_links: dict[int, int] = field(default_factory=dict)
    # Mangled names and DWARF scopes of functions (C++: to name the statics of overloads).
    function_linkage: dict[int, str] = field(default_factory=dict)
    function_scopes: dict[int, str] = field(default_factory=dict)
    # Declarations by DIE offset: (name, type, external[, linkage name, scope]).
    declarations: dict[int, tuple] = field(default_factory=dict)
    # C++ namespaces by DIE offset (qualified name), and the using-declarations, using-directives
    # and namespace aliases that import them: (scope, name or None, target DIE, is a directive).
    namespaces: dict[int, str] = field(default_factory=dict)
    imports: list[tuple[str, str | None, int, bool]] = field(default_factory=list)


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


class _Unit:
    """Per-unit decoding state: sizes, bases and the struct formats of this unit."""

    def __init__(
        self,
        sections: DebugSections,
        offset: int,
        version: int,
        address_size: int,
        offset_size: int,
    ) -> None:
        order = "<" if sections.little_endian else ">"
        self.sections = sections
        self.offset = offset
        self.version = version
        self.address_size = address_size
        self.offset_size = offset_size
        self.u16 = struct.Struct(order + "H")
        self.u32 = struct.Struct(order + "I")
        self.u64 = struct.Struct(order + "Q")
        self.byteorder = "little" if sections.little_endian else "big"
        self.str_offsets_base = 8 if version >= 5 else 0
        self.addr_base = 8 if version >= 5 else 0

    def uint(self, data: bytes, pos: int, size: int) -> int:
        if size == 4:
            return self.u32.unpack_from(data, pos)[0]
        if size == 8:
            return self.u64.unpack_from(data, pos)[0]
        if size == 2:
            return self.u16.unpack_from(data, pos)[0]
        if size == 1:
            return data[pos]
        if pos + size > len(data):
            raise DwarfFormatError("value runs past the end of its section")
        return int.from_bytes(data[pos : pos + size], self.byteorder)

    def string_at(self, section: bytes, offset: int) -> str:
        if not 0 <= offset < len(section):
            raise DwarfFormatError(f"string offset 0x{offset:x} outside its section")
        return _cstring(section, offset)[0]

    def strx(self, index: int) -> str:
        table = self.sections.str_offsets
        at = self.str_offsets_base + index * self.offset_size
        if at + self.offset_size > len(table):
            raise DwarfFormatError(f"string index {index} outside .debug_str_offsets")
        return self.string_at(self.sections.str, self.uint(table, at, self.offset_size))

    def addrx(self, index: int) -> int:
        table = self.sections.addr
        at = self.addr_base + index * self.address_size
        if at + self.address_size > len(table):
            raise DwarfFormatError(f"address index {index} outside .debug_addr")
        return self.uint(table, at, self.address_size)


_SIBLING_ONLY = frozenset({AT_SIBLING})
_SKIPPABLE = frozenset({_K_ULEB, _K_STRING, _K_BLOCK_ULEB, _K_BLOCK1})


def _plan(
    unit: _Unit, abbrev: Abbrev, wanted_set: frozenset[int]
) -> tuple[tuple[int | None, int, int, bool], ...]:
    """How to read a DIE of ``abbrev``: (attribute, form, implicit, wanted) per attribute, with
    the unwanted ones merged into skips, (None, byte count or skip kind, 0, False)."""
    steps: list[tuple[int | None, int, int, bool]] = []
    for attr, form, implicit in abbrev.attrs:
        wanted = attr in wanted_set
        size = None if form == 0x16 else _fixed_form_size(
            form, unit.address_size, unit.offset_size, unit.version)
        if not wanted and size is not None:
            if steps and steps[-1][0] is None and steps[-1][1] >= 0:
                steps[-1] = (None, steps[-1][1] + size, 0, False)
            else:
                steps.append((None, size, 0, False))
        elif not wanted and _VARIABLE_FORMS.get(form) in _SKIPPABLE:
            steps.append((None, _VARIABLE_FORMS[form], 0, False))
        else:
            steps.append((attr, form, implicit, wanted))
    return tuple(steps)


def _read_attrs(
    unit: _Unit, data: bytes, pos: int, abbrev: Abbrev, wanted_set: frozenset[int] = _WANTED
) -> tuple[dict[int, object], int]:
    """Decode the attributes of interest of one DIE; return them and the position after it."""
    values: dict[int, object] = {}
    plan = abbrev.plans.get(id(wanted_set))
    if plan is None:
        plan = abbrev.plans[id(wanted_set)] = _plan(unit, abbrev, wanted_set)
    for attr, form, implicit, wanted in plan:
        if attr is None:
            pos = pos + form if form >= 0 else _skip(data, pos, (form,))
            continue
        while form == 0x16:  # indirect: the real form precedes the value
            form, pos = _uleb(data, pos)
        if form in (0x13, 0x06):  # ref4 / data4
            if wanted:
                v = unit.u32.unpack_from(data, pos)[0]
                values[attr] = v + unit.offset if form == 0x13 else v
            pos += 4
        elif form in (0x0E, 0x1F):  # strp / line_strp
            if wanted:
                off = unit.uint(data, pos, unit.offset_size)
                section = unit.sections.str if form == 0x0E else unit.sections.line_str
                values[attr] = unit.string_at(section, off)
            pos += unit.offset_size
        elif form == 0x08:  # inline string
            s, pos = _cstring(data, pos)
            if wanted:
                values[attr] = s
        elif form == 0x19:  # flag_present
            values[attr] = True
        elif form == 0x0C:  # flag
            values[attr] = data[pos] != 0
            pos += 1
        elif form in (0x18, 0x09, 0x0A, 0x03, 0x04):  # exprloc / blocks
            if form in (0x18, 0x09):
                length, pos = _uleb(data, pos)
            elif form == 0x0A:
                length = data[pos]
                pos += 1
            elif form == 0x03:
                length = unit.u16.unpack_from(data, pos)[0]
                pos += 2
            else:
                length = unit.u32.unpack_from(data, pos)[0]
                pos += 4
            if pos + length > len(data):
                raise DwarfFormatError("block runs past the end of .debug_info")
            if wanted:
                values[attr] = bytes(data[pos : pos + length])
            pos += length
        elif form in (0x11, 0x12, 0x14):  # ref1/2/8
            size = {0x11: 1, 0x12: 2, 0x14: 8}[form]
            if wanted:
                values[attr] = unit.uint(data, pos, size) + unit.offset
            pos += size
        elif form == 0x15:  # ref_udata
            v, pos = _uleb(data, pos)
            values[attr] = v + unit.offset
        elif form == 0x10:  # ref_addr: absolute offset in .debug_info
            size = unit.address_size if unit.version <= 2 else unit.offset_size
            if wanted:
                values[attr] = unit.uint(data, pos, size)
            pos += size
        elif form in (0x1A, 0x1F02):  # strx / GNU_str_index
            v, pos = _uleb(data, pos)
            if wanted:
                values[attr] = ("strx", v)
        elif form in (0x25, 0x26, 0x27, 0x28):  # strx1..4
            size = form - 0x24
            if wanted:
                values[attr] = ("strx", unit.uint(data, pos, size))
            pos += size
        elif form in (0x0F, 0x0D):  # udata / sdata
            if form == 0x0F:
                v, pos = _uleb(data, pos)
            else:
                v, pos = _sleb(data, pos)
            if wanted:
                values[attr] = v
        elif form == 0x21:
            values[attr] = implicit
        else:
            size = _fixed_form_size(form, unit.address_size, unit.offset_size, unit.version)
            if size is None:
                kind = _VARIABLE_FORMS.get(form)
                if kind is None:
                    raise DwarfFormatError(f"unknown DWARF form 0x{form:x}")
                pos = _skip(data, pos, (kind,))
            else:
                if wanted and attr != AT_TYPE:
                    # A type reference through ref_sig8 or an alternate file stays unknown.
                    values[attr] = unit.uint(data, pos, size)
                pos += size
    # Strings by index are resolved only after the unit's base attributes are known.
    for key, value in values.items():
        if isinstance(value, tuple):
            values[key] = unit.strx(value[1])
    return values, pos


def _skip(data: bytes, pos: int, plan: tuple[int, ...]) -> int:
    for step in plan:
        if step >= 0:
            pos += step
        elif step == _K_ULEB:
            while data[pos] & 0x80:
                pos += 1
            pos += 1
        elif step == _K_STRING:
            pos = data.index(0, pos) + 1
        elif step == _K_BLOCK_ULEB:
            length, pos = _uleb(data, pos)
            pos += length
        elif step == _K_BLOCK1:
            pos += 1 + data[pos]
        else:
            # block2/block4/indirect depend on byte order or nesting: _read_attrs reads those.
            raise DwarfFormatError("internal: form needs the attribute reader")
    return pos


def _needs_slow_skip(abbrev: Abbrev) -> bool:
    return any(step in (_K_BLOCK2, _K_BLOCK4, _K_INDIRECT) for step in abbrev.skip)


def _static_location(unit: _Unit, expr: bytes) -> tuple[str, int | None]:
    """Classify a location expression: a plain static address, thread-local, or anything else."""
    if not expr:
        return "none", None
    op = expr[0]
    if op == OP_ADDR:
        end = 1 + unit.address_size
        if len(expr) < end:
            raise DwarfFormatError("truncated DW_OP_addr")
        address = int.from_bytes(expr[1:end], unit.byteorder)
    elif op in (OP_ADDRX, OP_GNU_ADDR_INDEX, OP_CONSTX, OP_GNU_CONST_INDEX):
        index, end = _uleb(expr, 1)
        address = unit.addrx(index)
    else:
        return "other", None
    rest = expr[end:]
    if not rest:
        return ("static", address) if op not in (OP_CONSTX, OP_GNU_CONST_INDEX) else ("other", None)
    if rest[0] in (OP_FORM_TLS_ADDRESS, OP_GNU_PUSH_TLS_ADDRESS):
        return "tls", None
    return "other", None


_SKIP = 0
_TOP = 1  # unit level and namespaces: variables, functions, (C++) classes
_FUNC = 2
_CLASS = 3  # a C++ class body: static member declarations, member function declarations


def scan(sections: DebugSections) -> ScanResult:
    """Scan every compile unit of ``sections.info``; raise ``DwarfFormatError`` if malformed."""
    try:
        return _scan(sections)
    except DwarfFormatError:
        raise
    except (IndexError, struct.error, KeyError, ValueError, OverflowError) as exc:
        # ValueError: bytes.index finding no NUL terminator before the end of a section.
        raise DwarfFormatError(f"malformed DWARF: {type(exc).__name__}: {exc}") from None


def _scan(sections: DebugSections) -> ScanResult:
    result = ScanResult()
    for unit, pos, unit_end, abbrevs in _units(sections):
        _scan_unit(unit, sections.info, pos, unit_end, abbrevs, result)
    return result


def _units(sections: DebugSections) -> Iterator[tuple[_Unit, int, int, dict[int, Abbrev]]]:
    """Every compile or partial unit: its state, first DIE, end and abbreviations."""
    info = sections.info
    order = "<" if sections.little_endian else ">"
    u16 = struct.Struct(order + "H")
    u32 = struct.Struct(order + "I")
    u64 = struct.Struct(order + "Q")
    abbrev_cache = sections.abbrev_tables
    offset = 0
    while offset + 11 <= len(info):
        length = u32.unpack_from(info, offset)[0]
        pos = offset + 4
        offset_size = 4
        if length == 0xFFFFFFFF:
            length = u64.unpack_from(info, pos)[0]
            pos += 8
            offset_size = 8
        elif length >= 0xFFFFFFF0:
            raise DwarfFormatError(f"reserved unit length 0x{length:x} at 0x{offset:x}")
        unit_end = pos + length
        if unit_end > len(info) or length < 7:
            raise DwarfFormatError(f"unit at 0x{offset:x} runs past the end of .debug_info")
        version = u16.unpack_from(info, pos)[0]
        pos += 2
        if not 2 <= version <= 5:
            raise DwarfFormatError(f"unsupported DWARF version {version} at 0x{offset:x}")
        unit_type = 1
        if version >= 5:
            unit_type = info[pos]
            address_size = info[pos + 1]
            abbrev_offset = info_offset(info, pos + 2, offset_size, u32, u64)
            pos += 2 + offset_size
            if unit_type in (2, 6):  # type units: signature + type offset
                pos += 8 + offset_size
            elif unit_type in (4, 5):  # skeleton / split: a DWO id
                pos += 8
        else:
            abbrev_offset = info_offset(info, pos, offset_size, u32, u64)
            address_size = info[pos + offset_size]
            pos += offset_size + 1
        if address_size not in (2, 4, 8):
            raise DwarfFormatError(f"unsupported address size {address_size} at 0x{offset:x}")
        if abbrev_offset >= len(sections.abbrev):
            raise DwarfFormatError(f"abbreviation offset 0x{abbrev_offset:x} out of range")
        key = (abbrev_offset, address_size, offset_size, version)
        abbrevs = abbrev_cache.get(key)
        if abbrevs is None:
            abbrevs = _parse_abbrevs(
                sections.abbrev, abbrev_offset, address_size, offset_size, version
            )
            abbrev_cache[key] = abbrevs
        if unit_type in (1, 3):
            unit = _Unit(sections, offset, version, address_size, offset_size)
            yield unit, pos, unit_end, abbrevs
        offset = unit_end


def info_offset(data: bytes, pos: int, size: int, u32: struct.Struct, u64: struct.Struct) -> int:
    return u32.unpack_from(data, pos)[0] if size == 4 else u64.unpack_from(data, pos)[0]


def _scan_unit(
    unit: _Unit,
    data: bytes,
    pos: int,
    end: int,
    abbrevs: dict[int, Abbrev],
    result: ScanResult,
) -> None:
    unit_index = len(result.units)
    unit_name = "?"
    cpp = False
    modes: list[int] = []
    scopes: list[str] = []  # the qualified scope of each level of ``modes``
    functions: list[tuple[str | None, int | None]] = []
    variables = result.variables
    slow = {code: _needs_slow_skip(a) for code, a in abbrevs.items()}
    while pos < end:
        code = data[pos]
        if code < 0x80:
            die_offset = pos
            pos += 1
        else:
            die_offset = pos
            code, pos = _uleb(data, pos)
        if code == 0:
            if not modes:
                break
            scopes.pop()
            if modes.pop() == _FUNC:
                functions.pop()
            if not modes:
                break
            continue
        abbrev = abbrevs.get(code)
        if abbrev is None:
            raise DwarfFormatError(f"unknown abbreviation {code} at 0x{die_offset:x}")
        mode = modes[-1] if modes else -1
        tag = abbrev.tag
        if cpp and abbrev.has_children and (
            (tag == TAG_NAMESPACE and mode == _TOP)
            or (tag in AGGREGATE_KINDS and tag != TAG_ENUMERATION and mode in (_TOP, _CLASS))
        ):
            attrs, pos = _read_attrs(unit, data, pos, abbrev)
            name = attrs.get(AT_NAME)
            if not isinstance(name, str):
                name = "(anonymous namespace)" if tag == TAG_NAMESPACE else None
            if name is None or attrs.get(AT_DECLARATION):
                modes.append(_SKIP)  # an anonymous class has no statics to name
            else:
                modes.append(_TOP if tag == TAG_NAMESPACE else _CLASS)
            scope = scopes[-1]
            scopes.append(f"{scope}::{name}" if scope else str(name))
            if tag == TAG_NAMESPACE:
                result.namespaces[die_offset] = scopes[-1]
            continue
        if cpp and mode == _TOP and tag in (TAG_IMPORTED_DECLARATION, TAG_IMPORTED_MODULE):
            attrs, pos = _read_attrs(unit, data, pos, abbrev)
            target = attrs.get(AT_IMPORT)
            name = attrs.get(AT_NAME)
            if isinstance(target, int):
                result.imports.append((scopes[-1], name if isinstance(name, str) else None,
                                       target, tag == TAG_IMPORTED_MODULE))
            if abbrev.has_children:
                modes.append(_SKIP)
                scopes.append("")
            continue
        if mode == _CLASS and tag in (TAG_VARIABLE, TAG_MEMBER, TAG_SUBPROGRAM):
            attrs, pos = _read_attrs(unit, data, pos, abbrev)
            name = attrs.get(AT_NAME)
            linkage = attrs.get(AT_LINKAGE_NAME, attrs.get(AT_MIPS_LINKAGE_NAME))
            linkage = linkage if isinstance(linkage, str) else None
            if tag == TAG_SUBPROGRAM:
                if isinstance(name, str):
                    result.function_names[die_offset] = name
                if linkage:
                    result.function_linkage[die_offset] = linkage
                result.function_scopes[die_offset] = scopes[-1]
            elif tag == TAG_VARIABLE or attrs.get(AT_DECLARATION):
                type_offset = attrs.get(AT_TYPE)
                result.declarations[die_offset] = (
                    name if isinstance(name, str) else None,
                    type_offset if isinstance(type_offset, int) else None,
                    True, linkage, scopes[-1],
                )
            if abbrev.has_children:
                modes.append(_SKIP)
                scopes.append("")
            continue
        if mode == _SKIP or (mode in (_TOP, _CLASS) and tag not in (
            TAG_VARIABLE, TAG_SUBPROGRAM)) or (
            mode == _FUNC and tag not in (TAG_VARIABLE, TAG_SUBPROGRAM, TAG_LEXICAL_BLOCK)
        ):
            if abbrev.has_children and abbrev.has_sibling and mode != _SKIP:
                attrs, after = _read_attrs(unit, data, pos, abbrev, _SIBLING_ONLY)
                sibling = attrs.get(AT_SIBLING)
                if isinstance(sibling, int) and after <= sibling <= end:
                    pos = sibling
                    continue
                pos = after
                modes.append(_SKIP)
                scopes.append("")
                continue
            if slow[code]:
                pos = _read_attrs(unit, data, pos, abbrev, _SIBLING_ONLY)[1]
            else:
                pos = _skip(data, pos, abbrev.skip)
            if abbrev.has_children:
                modes.append(_SKIP)
                scopes.append("")
            continue
        if mode == -1:
            # The unit DIE: bases for indexed strings and addresses come first.
            attrs, pos = _read_attrs_unit_die(unit, data, pos, abbrev)
            name = attrs.get(AT_NAME)
            unit_name = name if isinstance(name, str) else "?"
            cpp = attrs.get(AT_LANGUAGE) in CPP_LANGUAGES
            if tag not in (TAG_COMPILE_UNIT, TAG_PARTIAL_UNIT) or not abbrev.has_children:
                break
            modes.append(_TOP)
            scopes.append("")
            continue
        if tag == TAG_LEXICAL_BLOCK:
            pos = _read_attrs(unit, data, pos, abbrev, _SIBLING_ONLY)[1] if slow[code] else _skip(
                data, pos, abbrev.skip
            )
            if abbrev.has_children:
                modes.append(_FUNC)
                scopes.append(scopes[-1])
                functions.append(functions[-1])
            continue
        attrs, pos = _read_attrs(unit, data, pos, abbrev)
        linkage = attrs.get(AT_LINKAGE_NAME, attrs.get(AT_MIPS_LINKAGE_NAME))
        linkage = linkage if isinstance(linkage, str) else None
        if tag == TAG_SUBPROGRAM:
            name = attrs.get(AT_NAME)
            link = attrs.get(AT_SPECIFICATION, attrs.get(AT_ABSTRACT_ORIGIN))
            if isinstance(name, str):
                result.function_names[die_offset] = name
            if isinstance(link, int):
                result.function_links[die_offset] = link
            if linkage:
                result.function_linkage[die_offset] = linkage
            if scopes[-1]:
                result.function_scopes[die_offset] = scopes[-1]
            if abbrev.has_children:
                modes.append(_FUNC)
                scopes.append(scopes[-1])
                functions.append((name if isinstance(name, str) else None, die_offset))
            continue
        # A variable.
        if abbrev.has_children:
            modes.append(_SKIP)
            scopes.append("")
        name = attrs.get(AT_NAME)
        name = name if isinstance(name, str) else None
        type_offset = attrs.get(AT_TYPE)
        type_offset = type_offset if isinstance(type_offset, int) else None
        location = attrs.get(AT_LOCATION)
        declaration = bool(attrs.get(AT_DECLARATION, False))
        external = bool(attrs.get(AT_EXTERNAL, False))
        link = attrs.get(AT_SPECIFICATION, attrs.get(AT_ABSTRACT_ORIGIN))
        link = link if isinstance(link, int) else None
        if isinstance(location, bytes):
            storage, address = _static_location(unit, location)
        elif location is None:
            storage, address = ("const" if AT_CONST_VALUE in attrs else "none"), None
        else:
            storage, address = "other", None  # a location list: a local, not static storage
        if mode == _FUNC:
            if storage != "static":
                continue  # locals, parameters and optimised-out locals have no static storage
            function, function_offset = functions[-1]
        else:
            function, function_offset = None, None
            if declaration and link is None:
                result.declarations[die_offset] = (name, type_offset, external, linkage,
                                                   scopes[-1])
        variables.append(
            RawVariable(
                die_offset,
                unit_index,
                name,
                type_offset,
                address,
                storage,
                external,
                declaration,
                link,
                function,
                function_offset,
                linkage,
                scopes[-1] if mode != _FUNC else "",
            )
        )
    result.units.append(UnitInfo(unit.offset, unit.version, unit.address_size, unit_name))


def _read_attrs_unit_die(
    unit: _Unit, data: bytes, pos: int, abbrev: Abbrev
) -> tuple[dict[int, object], int]:
    # First pass finds the bases without resolving indexed strings (which need them).
    saved = unit.sections
    unit.sections = DebugSections(b"", b"", little_endian=saved.little_endian)
    try:
        probe, _ = _read_attrs_raw(unit, data, pos, abbrev)
    finally:
        unit.sections = saved
    base = probe.get(AT_STR_OFFSETS_BASE)
    if isinstance(base, int):
        unit.str_offsets_base = base
    base = probe.get(AT_ADDR_BASE, probe.get(AT_GNU_ADDR_BASE))
    if isinstance(base, int):
        unit.addr_base = base
    return _read_attrs(unit, data, pos, abbrev)


def _read_attrs_raw(
    unit: _Unit, data: bytes, pos: int, abbrev: Abbrev
) -> tuple[dict[int, object], int]:
    """Like ``_read_attrs`` but leaves string references unresolved (strings may be absent)."""
    values: dict[int, object] = {}
    for attr, form, _implicit in abbrev.attrs:
        while form == 0x16:
            form, pos = _uleb(data, pos)
        if attr in (AT_STR_OFFSETS_BASE, AT_ADDR_BASE, AT_GNU_ADDR_BASE) and form in (
            0x17,
            0x06,
            0x07,
        ):
            size = 4 if form == 0x06 else 8 if form == 0x07 else unit.offset_size
            values[attr] = unit.uint(data, pos, size)
            pos += size
            continue
        size = _fixed_form_size(form, unit.address_size, unit.offset_size, unit.version)
        if size is not None:
            pos += size
            continue
        kind = _VARIABLE_FORMS.get(form)
        if kind is None:
            raise DwarfFormatError(f"unknown DWARF form 0x{form:x}")
        if kind == _K_BLOCK2:
            pos += 2 + unit.u16.unpack_from(data, pos)[0]
        elif kind == _K_BLOCK4:
            pos += 4 + unit.u32.unpack_from(data, pos)[0]
        else:
            pos = _skip(data, pos, (kind,))
    return values, pos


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
