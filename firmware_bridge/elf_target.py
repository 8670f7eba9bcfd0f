"""``elf://PATH``: an ELF image as an offline memory target.

Reads return the initial contents of the image's allocated sections (``.bss`` and other
``NOBITS`` sections read as zeros); writes change an in-memory copy only, and sections without
``SHF_WRITE`` refuse them with ``READ_ONLY``, as a firmware would. Ranges outside the image, or
spanning two sections, fail with ``OUT_OF_RANGE``. Byte order and address size come from the
ELF header. The section headers are read once with pyelftools; a section's bytes are read from
the file the first time it is touched. There is no handshake, no parameters, log, status or
streams: those parts are ``None`` and ``capabilities`` is memory access only. Useful to inspect
a build without hardware and to test big-endian decoding.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from elftools.common.exceptions import ELFError
from elftools.elf.elffile import ELFFile

from .errors import LinkError, RemoteError
from .memory_only import MemoryOnlyTarget
from .protocol import MemRegion, Status

SHF_WRITE = 0x1
SHF_ALLOC = 0x2
MAX_PAYLOAD = 4096


@dataclass(frozen=True)
class ImageSection:
    """One allocated section of the image: where it lives and where its bytes are in the file."""

    name: str
    address: int
    size: int
    writable: bool
    nobits: bool
    file_offset: int

    def holds(self, address: int, length: int) -> bool:
        return self.address <= address and address + length <= self.address + self.size


class ElfTarget(MemoryOnlyTarget):
    """A memory-only target over one ELF file's allocated sections."""

    def __init__(self, path: str | Path, map_path: str | Path | None = None) -> None:
        self.elf_path = Path(path)
        self.map_path: Path | None = Path(map_path) if map_path is not None else None
        self.url = f"elf://{self.elf_path}"
        try:
            with open(self.elf_path, "rb") as stream:
                elf = ELFFile(stream)
                super().__init__("little" if elf.little_endian else "big",
                                 8 if elf.elfclass == 64 else 4)
                self.sections = [
                    ImageSection(
                        section.name,
                        section["sh_addr"],
                        section["sh_size"],
                        bool(section["sh_flags"] & SHF_WRITE),
                        section["sh_type"] == "SHT_NOBITS",
                        section["sh_offset"],
                    )
                    for section in elf.iter_sections()
                    if section["sh_flags"] & SHF_ALLOC and section["sh_size"] > 0
                ]
        except (OSError, ELFError) as exc:
            raise LinkError(f"cannot open {self.url}: {exc}") from exc
        self._images: dict[str, bytearray] = {}
        self._closed = False

    @classmethod
    def open(cls, path: str | Path, map_path: str | Path | None = None) -> ElfTarget:
        return cls(path, map_path)

    def close(self) -> None:
        self._images.clear()
        self._closed = True

    @property
    def alive(self) -> bool:
        return not self._closed

    @property
    def max_payload(self) -> int:
        return MAX_PAYLOAD

    def mem_regions(self) -> list[MemRegion] | None:
        """The allocated sections, as the regions a firmware would report."""
        return [MemRegion(s.address, s.size, True, s.writable, s.name) for s in self.sections]

    def _section_bytes(self, section: ImageSection) -> bytearray:
        if section.nobits:
            return bytearray(section.size)
        try:
            with open(self.elf_path, "rb") as stream:
                stream.seek(section.file_offset)
                data = stream.read(section.size)
        except OSError as exc:
            raise LinkError(f"{self.url}: cannot read section {section.name}: {exc}") from exc
        return bytearray(data.ljust(section.size, b"\0"))

    def _locate(self, address: int, length: int) -> tuple[bytearray, int, bool]:
        for section in self.sections:
            if section.holds(address, length):
                image = self._images.get(section.name)
                if image is None:
                    image = self._section_bytes(section)
                    self._images[section.name] = image
                return image, address - section.address, section.writable
        raise RemoteError(
            Status.OUT_OF_RANGE,
            f"0x{address:x}+{length} is not inside one allocated section of the ELF",
        )

    def read_memory(self, address: int, length: int) -> bytes:
        image, start, _ = self._locate(address, length)
        return bytes(image[start : start + length])

    def write_memory(self, address: int, data: bytes) -> None:
        image, start, writable = self._locate(address, len(data))
        if not writable:
            raise RemoteError(Status.READ_ONLY, f"0x{address:x} is in a read-only section")
        image[start : start + len(data)] = data

    def read_many(self, ranges: Sequence[tuple[int, int]]) -> list[bytes]:
        return [self.read_memory(a, n) for a, n in ranges]

    def masked_write(self, address: int, value: bytes, mask: bytes) -> bytes:
        if len(value) != len(mask) or not 1 <= len(value) <= 8:
            raise RemoteError(Status.BAD_LENGTH,
                              "masked write needs value and mask of equal width 1-8")
        current = self.read_memory(address, len(value))
        merged = bytes((c & ~m) | (v & m) for c, v, m in zip(current, value, mask, strict=True))
        self.write_memory(address, merged)
        return merged
