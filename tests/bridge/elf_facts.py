"""What the tests need to know from a firmware ELF: the GNU build-id and symbol values, read
with pyelftools, and the bit layout of a bitfield member (the simulated robot's own reader)."""

from __future__ import annotations

from pathlib import Path

from elftools.elf.elffile import ELFFile
from elftools.elf.sections import NoteSection, SymbolTableSection

from firmware_bridge.sim.symbols import bitfield_layout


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
    layout = bitfield_layout(path, member, sibling)
    return layout.byte_offset, layout.bit_offset, layout.bit_size
