"""The ELF container read with ``struct``: header, section and program header tables (the
loadable segments' address ranges), section contents, build-id.

This is all the introspection needs of an ELF file; reading it directly keeps pyelftools (and the
quarter of a second its import takes) out of a warm listing, which otherwise only reads the cache.
Compressed sections (``SHF_COMPRESSED``, zlib) are inflated on read. Anything malformed raises
``ElfFormatError`` with a one-line reason.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from typing import Any

SHF_COMPRESSED = 0x800
SHT_NOBITS = 8
SHN_XINDEX = 0xFFFF
PT_LOAD = 1
ELFCOMPRESS_ZLIB = 1
# Debug info of even a large firmware inflates to tens of MiB; far more is a zlib bomb.
MAX_INFLATED_BYTES = 1 << 30


class ElfFormatError(ValueError):
    """The file is not an ELF file this reader understands, or it is damaged."""


@dataclass(frozen=True)
class ElfSection:
    name: str
    type: int
    flags: int
    address: int
    offset: int
    size: int
    link: int


class ElfFile:
    """An ELF image over bytes (or an mmap); see the module docstring."""

    def __init__(self, content: Any) -> None:
        self._content = content
        try:
            self._parse()
        except (struct.error, IndexError, UnicodeDecodeError) as exc:
            raise ElfFormatError(f"truncated or damaged headers ({exc})") from None

    def _parse(self) -> None:
        data = self._content
        if len(data) < 52 or bytes(data[:4]) != b"\x7fELF":
            raise ElfFormatError("no ELF magic number")
        elf_class, encoding = data[4], data[5]
        if elf_class not in (1, 2) or encoding not in (1, 2):
            raise ElfFormatError(f"unknown ELF class {elf_class} or data encoding {encoding}")
        self.elfclass = 64 if elf_class == 2 else 32
        self.little_endian = encoding == 1
        order = "<" if self.little_endian else ">"
        self._order = order
        if self.elfclass == 64:
            fields = struct.unpack_from(order + "HHIQQQIHHHHHH", data, 16)
            (_, machine, _, _, phoff, shoff, _, _, phentsize, phnum, shentsize, shnum,
             shstrndx) = fields
            section_format, minimum = order + "IIQQQQIIQQ", 64
        else:
            fields = struct.unpack_from(order + "HHIIIIIHHHHHH", data, 16)
            (_, machine, _, _, phoff, shoff, _, _, phentsize, phnum, shentsize, shnum,
             shstrndx) = fields
            section_format, minimum = order + "IIIIIIIIII", 40
        self.machine = machine
        self.load_segments = self._load_segments(phoff, phentsize, phnum)
        self.sections: list[ElfSection] = []
        if shoff == 0:
            return
        if shentsize < minimum:
            raise ElfFormatError(f"section header size {shentsize} too small")
        raw: list[tuple[int, ...]] = []
        first = struct.unpack_from(section_format, data, shoff)
        if shnum == 0:
            shnum = first[5]  # the real count lives in section 0's sh_size
        if shstrndx == SHN_XINDEX:
            shstrndx = first[6]
        if shoff + shnum * shentsize > len(data) or shnum > 65536 * 16:
            raise ElfFormatError("the section table runs past the end of the file")
        for index in range(shnum):
            raw.append(struct.unpack_from(section_format, data, shoff + index * shentsize))
        names = b""
        if 0 < shstrndx < len(raw):
            names_header = raw[shstrndx]
            names = bytes(data[names_header[4] : names_header[4] + names_header[5]])
        for header in raw:
            name_offset, kind, flags, address, offset, size, link = header[:7]
            end = names.find(b"\0", name_offset)
            name = names[name_offset : end if end >= 0 else None].decode("utf-8", "replace")
            self.sections.append(ElfSection(name, kind, flags, address, offset, size, link))

    def _load_segments(self, phoff: int, phentsize: int, phnum: int) -> list[tuple[int, int]]:
        """(address, memory size) of each ``PT_LOAD`` segment. The program headers are only a
        hint to the introspection (where memory exists), so damaged ones are none at all."""
        if self.elfclass == 64:
            # p_type, p_flags, p_offset, p_vaddr, p_paddr, p_filesz, p_memsz, p_align
            fmt, kind_at, address_at, size_at = self._order + "IIQQQQQQ", 0, 3, 6
        else:
            # p_type, p_offset, p_vaddr, p_paddr, p_filesz, p_memsz, p_flags, p_align
            fmt, kind_at, address_at, size_at = self._order + "IIIIIIII", 0, 2, 5
        if (phoff == 0 or phentsize < struct.calcsize(fmt) or phnum > 65535
                or phoff + phnum * phentsize > len(self._content)):
            return []
        segments = []
        for index in range(phnum):
            header = struct.unpack_from(fmt, self._content, phoff + index * phentsize)
            if header[kind_at] == PT_LOAD and header[size_at] > 0:
                segments.append((header[address_at], header[size_at]))
        return segments

    def section_by_name(self, name: str) -> ElfSection | None:
        return next((s for s in self.sections if s.name == name), None)

    def data(self, section: ElfSection) -> bytes:
        """The section's contents (inflated if compressed; empty for NOBITS)."""
        if section.type == SHT_NOBITS:
            return b""
        if section.offset + section.size > len(self._content):
            raise ElfFormatError(f"section {section.name} runs past the end of the file")
        raw = bytes(self._content[section.offset : section.offset + section.size])
        if not section.flags & SHF_COMPRESSED:
            return raw
        header = self._order + ("IIQQ" if self.elfclass == 64 else "III")
        if len(raw) < struct.calcsize(header):
            raise ElfFormatError(f"section {section.name} is too short for its compression header")
        fields = struct.unpack_from(header, raw, 0)
        kind, inflated_size = fields[0], fields[2 if self.elfclass == 64 else 1]
        if kind != ELFCOMPRESS_ZLIB:
            raise ElfFormatError(f"section {section.name} uses compression {kind}, not zlib")
        # Inflate no more than the header promises, and refuse a promise no firmware needs: a
        # few bytes of zlib can otherwise claim gigabytes.
        if inflated_size > MAX_INFLATED_BYTES:
            raise ElfFormatError(f"section {section.name} claims to inflate to "
                                 f"{inflated_size:,} bytes; refusing more than "
                                 f"{MAX_INFLATED_BYTES:,}")
        import zlib  # rare in firmware builds: not imported by every load

        try:
            inflater = zlib.decompressobj()
            data = inflater.decompress(raw[struct.calcsize(header):], inflated_size + 1)
        except zlib.error as exc:
            raise ElfFormatError(f"section {section.name} does not inflate: {exc}") from None
        if len(data) != inflated_size:
            raise ElfFormatError(f"section {section.name} inflates to "
                                 f"{'more' if len(data) > inflated_size else 'fewer'} bytes "
                                 f"than its header's {inflated_size:,}")
        return data

    def build_id(self) -> bytes:
        """The GNU build-id note's bytes, or b"" without one."""
        section = self.section_by_name(".note.gnu.build-id")
        if section is None:
            return b""
        notes = self.data(section)
        pos = 0
        while pos + 12 <= len(notes):
            namesz, descsz, kind = struct.unpack_from(self._order + "III", notes, pos)
            pos += 12
            name_end = pos + (namesz + 3) // 4 * 4
            desc = notes[name_end : name_end + descsz]
            if kind == 3 and notes[pos : pos + namesz].rstrip(b"\0") == b"GNU":  # NT_GNU_BUILD_ID
                return desc
            pos = name_end + (descsz + 3) // 4 * 4
        return b""
