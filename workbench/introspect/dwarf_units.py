"""Walking the units of ``.debug_info`` and decoding one DIE's attributes, at byte level.

``_units`` yields every compile or partial unit with its decoding state (``_Unit``: sizes,
string-offset and address bases, struct formats), its first DIE and its abbreviations, parsed
once per table and shared through ``DebugSections.abbrev_tables``. ``_read_attrs`` decodes the
wanted attributes of a DIE by a per-abbreviation plan and ``_skip`` jumps over the rest; the
unit DIE is read twice, first for its bases, which its indexed strings need. Used by the
variable scan (``dwarf_scan``), the type index (``dwarf_type_index``) and the DIE reader
(``dwarf_dies``). Malformed input raises ``DwarfFormatError``.
"""

from __future__ import annotations

import struct
from collections.abc import Iterator

from .dwarf_forms import (
    _K_BLOCK1,
    _K_BLOCK2,
    _K_BLOCK4,
    _K_BLOCK_ULEB,
    _K_INDIRECT,
    _K_STRING,
    _K_ULEB,
    _VARIABLE_FORMS,
    _WANTED,
    AT_ADDR_BASE,
    AT_GNU_ADDR_BASE,
    AT_SIBLING,
    AT_STR_OFFSETS_BASE,
    AT_TYPE,
    Abbrev,
    DebugSections,
    DwarfFormatError,
    _cstring,
    _fixed_form_size,
    _parse_abbrevs,
    _sleb,
    _uleb,
)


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
