"""What the tests need to know from a firmware ELF, read independently with pyelftools:
the GNU build-id, symbol values, and the bit layout of a bitfield member."""

from __future__ import annotations

from pathlib import Path

from elftools.elf.elffile import ELFFile
from elftools.elf.sections import NoteSection, SymbolTableSection


def gnu_build_id(path: Path) -> bytes:
    with open(path, "rb") as f:
        elf = ELFFile(f)
        for section in elf.iter_sections():
            if isinstance(section, NoteSection):
                for note in section.iter_notes():
                    if note["n_type"] == "NT_GNU_BUILD_ID":
                        return bytes.fromhex(note["n_desc"])
    raise LookupError(f"{path} has no GNU build-id note")


def symbol(path: Path, name: str) -> tuple[int, int]:
    """``(st_value, st_size)`` of a symbol (global or file-local) in ``.symtab``."""
    with open(path, "rb") as f:
        elf = ELFFile(f)
        table = elf.get_section_by_name(".symtab")
        assert isinstance(table, SymbolTableSection), f"{path} has no .symtab"
        matches = table.get_symbol_by_name(name)
        if not matches:
            raise LookupError(f"{path} has no symbol {name!r}")
        return matches[0]["st_value"], matches[0]["st_size"]


def bitfield(path: Path, member: str, sibling: str) -> tuple[int, int, int]:
    """``(byte_offset, bit_offset_from_lsb, bit_size)`` of ``member`` in the struct that also
    has a member named ``sibling`` (little-endian targets only)."""
    with open(path, "rb") as f:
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
                    attrs = members[member].attributes
                    size = attrs["DW_AT_bit_size"].value
                    if "DW_AT_data_bit_offset" in attrs:
                        bit = attrs["DW_AT_data_bit_offset"].value
                    else:  # DWARF <= 4: offset of the MSB within the storage unit
                        unit = attrs["DW_AT_byte_size"].value * 8
                        base = attrs.get("DW_AT_data_member_location")
                        msb = attrs["DW_AT_bit_offset"].value
                        bit = (base.value if base else 0) * 8 + unit - msb - size
                    return bit // 8, bit % 8, size
    raise LookupError(f"no struct with members {member!r} and {sibling!r} in {path}")
