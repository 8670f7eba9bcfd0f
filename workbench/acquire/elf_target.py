"""``elf://PATH``: an ELF image as an offline memory target.

Reads return the initial contents of the image's allocated sections (``.bss`` and other
``NOBITS`` sections read as zeros); writes change an in-memory copy only, and sections without
``SHF_WRITE`` refuse them with ``READ_ONLY``, as a firmware would. Ranges outside the image, or
spanning two sections, fail with ``OUT_OF_RANGE``. Byte order and address size come from the
ELF header. Useful to inspect a build without hardware and to test big-endian decoding.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from firmware_bridge.api import ByteOrder
from firmware_bridge.errors import RemoteError
from workbench.introspect.program import Program

OUT_OF_RANGE = 4
READ_ONLY = 5


class ElfTarget:
    """A ``MemoryTarget`` over the allocated sections of one ELF file."""

    def __init__(self, program: Program) -> None:
        self.program = program
        self._images: dict[str, bytearray] = {}
        self.elf_path: Path = program.path
        self.map_path: Path | None = program.map_path
        self.hello = None

    @classmethod
    def open(cls, path: str | Path, map_path: str | Path | None = None) -> ElfTarget:
        return cls(Program.load(path, map_path=map_path))

    def __enter__(self) -> ElfTarget:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        self._images.clear()

    @property
    def byte_order(self) -> ByteOrder:
        return self.program.byte_order

    @property
    def address_size(self) -> int:
        return self.program.address_size

    @property
    def max_payload(self) -> int:
        return 4096

    def _locate(self, address: int, length: int) -> tuple[bytearray, int, bool]:
        for section in self.program.sections:
            if section.contains(address) and address + length <= section.address + section.size:
                image = self._images.get(section.name)
                if image is None:
                    image = bytearray(self.program.section_bytes(section))
                    self._images[section.name] = image
                return image, address - section.address, section.writable
        raise RemoteError(
            OUT_OF_RANGE, f"0x{address:x}+{length} is not inside one allocated section of the ELF"
        )

    def read_memory(self, address: int, length: int) -> bytes:
        image, start, _ = self._locate(address, length)
        return bytes(image[start : start + length])

    def write_memory(self, address: int, data: bytes) -> None:
        image, start, writable = self._locate(address, len(data))
        if not writable:
            raise RemoteError(READ_ONLY, f"0x{address:x} is in a read-only section")
        image[start : start + len(data)] = data

    def read_many(self, ranges: Sequence[tuple[int, int]]) -> list[bytes]:
        return [self.read_memory(a, n) for a, n in ranges]

    def masked_write(self, address: int, value: bytes, mask: bytes) -> bytes:
        if len(value) != len(mask) or not 1 <= len(value) <= 8:
            raise RemoteError(2, "masked write needs value and mask of equal width 1-8")
        current = self.read_memory(address, len(value))
        merged = bytes((c & ~m) | (v & m) for c, v, m in zip(current, value, mask, strict=True))
        self.write_memory(address, merged)
        return merged
