"""Random access to DWARF DIEs straight from the section bytes, for the lazy type resolver.

pyelftools builds each DIE through its ``construct`` parser, which dominates the time to resolve
thousands of types; this reader decodes a DIE with the scanner's own attribute reader
(``dwarf_scan``) instead, many times faster. It offers the part of pyelftools' DIE interface
that ``types.TypeResolver`` uses: ``tag`` and ``attributes`` by name (plain values, not
pyelftools' attribute records),
``offset``, ``iter_children``, ``get_parent``, ``get_DIE_from_attribute`` and the unit's
``address_size``, ``cu_offset`` and top DIE. DIEs and units are decoded on first use and kept.
Malformed data raises ``DwarfFormatError`` (or ``ValueError`` for an offset outside every unit).
"""

from __future__ import annotations

import struct
from bisect import bisect_right
from collections.abc import Iterator
from typing import Any

from .dwarf_forms import Abbrev, DebugSections, DwarfFormatError, _parse_abbrevs, _uleb
from .dwarf_units import _read_attrs, _read_attrs_unit_die, _Unit, info_offset


def _names(enum: dict[str, int]) -> dict[int, str]:
    names: dict[int, str] = {}
    for name, code in enum.items():
        names.setdefault(code, name)  # the first spelling pyelftools lists is the standard one
    return names


def _enums() -> tuple[dict[int, str], dict[int, str]]:
    from elftools.dwarf.enums import ENUM_DW_AT, ENUM_DW_TAG

    return _names(ENUM_DW_TAG), _names(ENUM_DW_AT)


TAG_NAMES, ATTRIBUTE_NAMES = _enums()

AT_SIBLING = 0x01


# Every attribute code (DW_AT_hi_user is 0x3fff): the filter that wants them all, as a set so
# that the attribute reader's membership test stays in C.
_ALL = frozenset(range(0x4000))


class Die:
    """One DIE; see the module docstring for the part of pyelftools' interface it offers."""

    __slots__ = (
        "_abbrev",
        "_children_at",
        "_end",
        "_parent",
        "_refs",
        "attributes",
        "cu",
        "offset",
        "tag",
    )

    def __init__(self, unit: UnitDies, offset: int, abbrev: Abbrev, values: dict[int, object],
                 children_at: int) -> None:
        self.offset = offset
        self.cu = unit
        self._abbrev = abbrev
        self.tag = TAG_NAMES.get(abbrev.tag) or f"DW_TAG_0x{abbrev.tag:x}"
        self._refs = values
        names = ATTRIBUTE_NAMES
        self.attributes = {names.get(code) or f"DW_AT_0x{code:x}": value
                           for code, value in values.items()}
        self._children_at = children_at  # the first child's offset, or the DIE's end
        self._end: int | None = None if abbrev.has_children else children_at
        self._parent: Die | None = None

    @property
    def has_children(self) -> bool:
        return self._abbrev.has_children

    def iter_children(self) -> Iterator[Die]:
        if not self._abbrev.has_children:
            return
        pos = self._children_at
        while True:
            if pos >= self.cu.end:
                raise DwarfFormatError(f"children of the DIE at 0x{self.offset:x} run past "
                                       "the end of their unit")
            if self.cu.data[pos] == 0:
                self._end = pos + 1
                return
            child = self.cu.die_at(pos)
            child._parent = self
            yield child
            pos = child.end()

    def end(self) -> int:
        """The offset just past this DIE and all its children."""
        if self._end is None:
            sibling = self._refs.get(AT_SIBLING)
            if isinstance(sibling, int) and self._children_at <= sibling <= self.cu.end:
                self._end = sibling
            else:
                for _ in self.iter_children():
                    pass
        assert self._end is not None
        return self._end

    def get_parent(self) -> Die | None:
        if self._parent is None and self.offset != self.cu.top_offset:
            self.cu.find_parents(self.offset)
        return self._parent

    def get_DIE_from_attribute(self, name: str) -> Die:
        value = self.attributes[name]
        if not isinstance(value, int) or isinstance(value, bool):
            raise DwarfFormatError(f"{name} of the DIE at 0x{self.offset:x} is no reference")
        return self.cu.reader.die_at(value)


class UnitDies:
    """The DIEs of one unit: header fields, abbreviations and the DIEs decoded so far."""

    def __init__(self, reader: DieReader, offset: int) -> None:
        self.reader = reader
        self.cu_offset = offset
        self.data = reader.sections.info
        header = _unit_header(reader.sections, offset)
        version, address_size, offset_size, abbrev_offset, first, self.end = header
        self._address_size = address_size
        self.state = _Unit(reader.sections, offset, version, address_size, offset_size)
        self.abbrevs = reader.abbrevs(abbrev_offset, address_size, offset_size, version)
        self.dies: dict[int, Die] = {}
        self.top_offset = first
        code, pos = _uleb(self.data, first)
        abbrev = self.abbrevs.get(code)
        if abbrev is None:
            raise DwarfFormatError(f"unknown abbreviation {code} at 0x{first:x}")
        values, after = _read_attrs_unit_die(self.state, self.data, pos, abbrev)
        self.dies[first] = Die(self, first, abbrev, values, after)

    def __getitem__(self, key: str) -> Any:
        if key == "address_size":
            return self._address_size
        raise KeyError(key)

    def get_top_DIE(self) -> Die:
        return self.dies[self.top_offset]

    def die_at(self, offset: int) -> Die:
        die = self.dies.get(offset)
        if die is not None:
            return die
        if not self.top_offset <= offset < self.end:
            raise DwarfFormatError(f"DIE offset 0x{offset:x} outside its unit")
        code, pos = _uleb(self.data, offset)
        abbrev = self.abbrevs.get(code)
        if abbrev is None:
            raise DwarfFormatError(f"unknown abbreviation {code} at 0x{offset:x}")
        values, after = _read_attrs(self.state, self.data, pos, abbrev, _ALL)
        die = self.dies[offset] = Die(self, offset, abbrev, values, after)
        return die

    def find_parents(self, offset: int) -> None:
        """Walk down from the unit DIE to ``offset``, setting the parent of each DIE passed."""
        current = self.get_top_DIE()
        for _ in range(256):
            for child in current.iter_children():
                if child.offset == offset:
                    return
                if child.offset < offset < child.end():
                    current = child
                    break
            else:
                return


class DieReader:
    """DIEs by absolute ``.debug_info`` offset, given the offsets of the units."""

    def __init__(self, sections: DebugSections, unit_offsets: list[int]) -> None:
        self.sections = sections
        self._unit_offsets = unit_offsets
        self._units: dict[int, UnitDies] = {}
        self._abbrevs = sections.abbrev_tables

    def abbrevs(self, offset: int, address_size: int, offset_size: int,
                version: int) -> dict[int, Abbrev]:
        key = (offset, address_size, offset_size, version)
        table = self._abbrevs.get(key)
        if table is None:
            table = self._abbrevs[key] = _parse_abbrevs(
                self.sections.abbrev, offset, address_size, offset_size, version)
        return table

    def unit_of(self, offset: int) -> UnitDies:
        index = bisect_right(self._unit_offsets, offset) - 1
        if index < 0:
            raise ValueError(f"no unit contains DIE offset 0x{offset:x}")
        start = self._unit_offsets[index]
        unit = self._units.get(start)
        if unit is None:
            unit = self._units[start] = UnitDies(self, start)
        return unit

    def die_at(self, offset: int) -> Die:
        try:
            return self.unit_of(offset).die_at(offset)
        except (IndexError, struct.error, KeyError, OverflowError) as exc:
            raise DwarfFormatError(f"malformed DWARF at 0x{offset:x}: {exc}") from None


def _unit_header(sections: DebugSections, offset: int) -> tuple[int, int, int, int, int, int]:
    """(version, address size, offset size, abbreviation offset, first DIE, end) of a unit."""
    info = sections.info
    order = "<" if sections.little_endian else ">"
    u32, u64, u16 = struct.Struct(order + "I"), struct.Struct(order + "Q"), struct.Struct(
        order + "H")
    length = u32.unpack_from(info, offset)[0]
    pos = offset + 4
    offset_size = 4
    if length == 0xFFFFFFFF:
        length = u64.unpack_from(info, pos)[0]
        pos += 8
        offset_size = 8
    end = pos + length
    version = u16.unpack_from(info, pos)[0]
    pos += 2
    if version >= 5:
        unit_type = info[pos]
        address_size = info[pos + 1]
        abbrev_offset = info_offset(info, pos + 2, offset_size, u32, u64)
        pos += 2 + offset_size
        if unit_type in (2, 6):
            pos += 8 + offset_size
        elif unit_type in (4, 5):
            pos += 8
    else:
        abbrev_offset = info_offset(info, pos, offset_size, u32, u64)
        address_size = info[pos + offset_size]
        pos += offset_size + 1
    if end > len(info) or not 2 <= version <= 5:
        raise DwarfFormatError(f"unit at 0x{offset:x} is malformed")
    return version, address_size, offset_size, abbrev_offset, pos, end
