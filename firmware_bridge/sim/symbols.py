"""Where the simulated robot's globals live at run time, from its ELF (with pyelftools).

A scenario reads firmware state (the robot layer's bus statistics) and flips system flags
(``fw_flags.torque_on``) the way the workbench does on any target: the symbol's address from
``.symtab`` plus the load bias that HELLO's anchor gives, and a bitfield's position from the
DWARF description of its struct. Only little-endian targets are handled (the host library).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from elftools.elf.elffile import ELFFile
from elftools.elf.sections import SymbolTableSection

from ..protocol import Hello


@dataclass(frozen=True)
class Bitfield:
    byte_offset: int
    bit_offset: int  # from the least significant bit of that byte
    bit_size: int

    def mask(self, width: int) -> bytes:
        bits = ((1 << self.bit_size) - 1) << (self.byte_offset * 8 + self.bit_offset)
        return bits.to_bytes(width, "little")

    def value(self, value: int, width: int) -> bytes:
        bits = (value & ((1 << self.bit_size) - 1)) << (self.byte_offset * 8 + self.bit_offset)
        return bits.to_bytes(width, "little")


class FirmwareSymbols:
    """Run-time addresses of one running image's symbols."""

    def __init__(self, elf_path: Path, hello: Hello) -> None:
        self.elf_path = elf_path
        self._values: dict[str, tuple[int, int]] = {}
        with open(elf_path, "rb") as f:
            elf = ELFFile(f)
            table = elf.get_section_by_name(".symtab")
            if not isinstance(table, SymbolTableSection):
                raise LookupError(f"{elf_path} has no symbol table")
            for sym in table.iter_symbols():
                if sym.name and sym["st_info"]["type"] == "STT_OBJECT":
                    self._values.setdefault(sym.name, (sym["st_value"], sym["st_size"]))
        anchor, _ = self._lookup(hello.anchor_symbol)
        self.load_bias = hello.anchor_address - anchor

    def _lookup(self, name: str) -> tuple[int, int]:
        try:
            return self._values[name]
        except KeyError:
            raise LookupError(f"{self.elf_path.name} has no object named {name!r}") from None

    def address(self, name: str) -> int:
        return self._lookup(name)[0] + self.load_bias

    def size(self, name: str) -> int:
        return self._lookup(name)[1]

    def bitfield(self, member: str, sibling: str) -> Bitfield:
        """Layout of bitfield ``member`` in the struct that also has a member ``sibling``."""
        return bitfield_layout(self.elf_path, member, sibling)


def bitfield_layout(elf_path: Path, member: str, sibling: str) -> Bitfield:
    """Layout of bitfield ``member`` in the struct of ``elf_path`` that also has a member
    ``sibling`` (the first such struct in the DWARF; little-endian targets)."""
    with open(elf_path, "rb") as f:
        elf = ELFFile(f)
        for cu in elf.get_dwarf_info().iter_CUs():
            for die in cu.iter_DIEs():
                if die.tag != "DW_TAG_structure_type":
                    continue
                members = {
                    child.attributes["DW_AT_name"].value.decode(): child
                    for child in die.iter_children()
                    if child.tag == "DW_TAG_member" and "DW_AT_name" in child.attributes
                }
                if member in members and sibling in members:
                    return _bit_layout(members[member].attributes)
    raise LookupError(f"no struct with members {member!r} and {sibling!r} in {elf_path}")


def _bit_layout(attrs: dict) -> Bitfield:  # type: ignore[type-arg]
    size = attrs["DW_AT_bit_size"].value
    if "DW_AT_data_bit_offset" in attrs:
        bit = attrs["DW_AT_data_bit_offset"].value
    else:  # DWARF 2-3: the offset of the most significant bit within the storage unit
        unit = attrs["DW_AT_byte_size"].value * 8
        base = attrs.get("DW_AT_data_member_location")
        bit = (base.value if base else 0) * 8 + unit - attrs["DW_AT_bit_offset"].value - size
    return Bitfield(bit // 8, bit % 8, size)
