"""What the tests need to know from a firmware ELF: the GNU build-id and symbol values, read
with pyelftools, and the bit layout of a bitfield member (from the workbench's DWARF reader)."""

from __future__ import annotations

from pathlib import Path

from elftools.elf.elffile import ELFFile
from elftools.elf.sections import NoteSection, SymbolTableSection

from workbench.introspect.program import Program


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


def bitfield(path: Path, access_path: str) -> tuple[int, int, int]:
    """``(byte_offset, bit_offset_from_lsb, bit_size)`` of the bitfield at ``access_path``
    (e.g. ``fw_flags.mode``): the byte from the start of its variable, the bit within that
    byte (little-endian targets only)."""
    node = Program.load(path).resolve(access_path)
    if not node.is_bitfield or node.address is None or node.variable.address is None:
        raise LookupError(f"{access_path} in {path} is not a bitfield in memory")
    return node.address - node.variable.address, node.bit_offset or 0, node.bit_size or 0
