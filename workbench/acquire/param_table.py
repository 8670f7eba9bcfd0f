"""Which variables back the firmware's registered parameters, read from the ELF's own tables.

The firmware describes each tunable in a ``const param_def_t`` (``firmware/core/param.h``) whose
``ptr`` member holds the address of the global behind it and whose ``name`` member points to the
parameter's name. Every variable of that type, or an array of it, is such a table, so reading
those fields out of the image gives an exact map from variable address to parameter name: no
guessing by value or by name. For a shared object (the simulated robot's library) the pointers
are link-time addresses carried by ``R_*_RELATIVE`` relocations; their addends are applied when
the section bytes do not hold them already. The size of each backing global follows from the
entry's ``type`` (``param_type_size``). A table that cannot be read is skipped, never an error:
the check only adds a warning to a write.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

from workbench.introspect.program import IntrospectError, Program
from workbench.introspect.types import CType

TYPE_NAME = "param_def_t"
# param_type_size(): BOOL, U8, I8, U16, I16, U32, I32, F32
_TYPE_SIZES = (1, 1, 1, 2, 2, 4, 4, 4)
_RELATIVE = {"EM_X86_64": 8, "EM_AARCH64": 1027, "EM_RISCV": 3, "EM_386": 8, "EM_ARM": 23}
_MAX_NAME = 256
_FOUND: weakref.WeakKeyDictionary[Program, list[BackedParameter]] = weakref.WeakKeyDictionary()


@dataclass(frozen=True)
class BackedParameter:
    name: str
    address: int  # ELF address of the global that holds the value
    size: int
    table: str  # the variable (and index) the entry was read from, e.g. "walk_params[3]"


def backed_parameters(program: Program) -> list[BackedParameter]:
    """Every parameter entry found in the program's ``param_def_t`` tables (read once)."""
    found = _FOUND.get(program)
    if found is None:
        found = _FOUND[program] = _read_tables(program)
    return found


def _read_tables(program: Program) -> list[BackedParameter]:
    image = _Image(program)
    found: list[BackedParameter] = []
    for var in program.variables:
        # A table is initialised data: never in a NOBITS section such as .bss.
        if var.address is None or _nobits(program, var.address):
            continue
        try:
            ctype = program.type_of(var)
        except IntrospectError:
            continue
        stripped = ctype.strip()
        if _is_param_def(ctype):
            entries = [(var.name, var.address, stripped)]
        elif stripped.kind == "array" and stripped.target is not None and _is_param_def(
            stripped.target
        ):
            element = stripped.target.strip()
            step = element.byte_size or 0
            count = stripped.count or 0
            entries = [(f"{var.name}[{i}]", var.address + i * step, element)
                       for i in range(count)] if step else []
        else:
            continue
        for label, address, struct in entries:
            entry = _entry(program, image, label, address, struct)
            if entry is not None:
                found.append(entry)
    return found


def _nobits(program: Program, address: int) -> bool:
    return any(s.nobits and s.contains(address) for s in program.sections)


def overlapping(params: list[BackedParameter], address: int, size: int) -> list[BackedParameter]:
    """The parameters whose global shares a byte with ``[address, address + size)``."""
    return [p for p in params if p.address < address + size and address < p.address + p.size]


def _is_param_def(ctype: CType) -> bool:
    current: CType | None = ctype
    for _ in range(64):
        if current is None or current.kind not in ("typedef", "qual"):
            return False
        if current.kind == "typedef" and current.name == TYPE_NAME:
            return True
        current = current.target
    return False


def _entry(
    program: Program, image: _Image, label: str, address: int, struct: CType
) -> BackedParameter | None:
    members = {m.name: m for m in struct.members if m.name}
    if not {"name", "type", "ptr"} <= members.keys():
        return None
    width = program.address_size
    name_at = image.pointer(address + members["name"].offset, width)
    ptr = image.pointer(address + members["ptr"].offset, width)
    kind = image.integer(address + members["type"].offset, members["type"].type.byte_size or 4)
    if name_at is None or not ptr or kind is None:
        return None
    name = image.string(name_at)
    if name is None:
        return None
    size = _TYPE_SIZES[kind] if 0 <= kind < len(_TYPE_SIZES) else 4
    return BackedParameter(name, ptr, size, label)


class _Image:
    """Reads of the ELF's initial contents by ELF address, relocation addends applied."""

    def __init__(self, program: Program) -> None:
        self.program = program
        self._bytes: dict[str, bytes] = {}
        self._addends = _relative_addends(program)

    def read(self, address: int, length: int) -> bytes | None:
        for section in self.program.sections:
            if section.contains(address) and address + length <= section.address + section.size:
                data = self._bytes.get(section.name)
                if data is None:
                    data = self._bytes[section.name] = self.program.section_bytes(section)
                start = address - section.address
                return data[start : start + length]
        return None

    def integer(self, address: int, length: int) -> int | None:
        data = self.read(address, length)
        return None if data is None else int.from_bytes(data, self.program.byte_order)

    def pointer(self, address: int, width: int) -> int | None:
        if address in self._addends:
            return self._addends[address]
        return self.integer(address, width)

    def string(self, address: int) -> str | None:
        for section in self.program.sections:
            if section.contains(address):
                end = min(section.address + section.size, address + _MAX_NAME)
                data = self.read(address, end - address) or b""
                if b"\0" not in data:
                    return None
                return data.split(b"\0", 1)[0].decode("utf-8", "replace")
        return None


def _relative_addends(program: Program) -> dict[int, int]:
    """Address -> addend of the RELA relative relocations of a shared object (else empty)."""
    try:
        from elftools.elf.elffile import ELFFile
        from elftools.elf.relocation import RelocationSection

        with open(program.path, "rb") as stream:
            elf = ELFFile(stream)
            if elf["e_type"] != "ET_DYN":
                return {}
            relative = _RELATIVE.get(elf["e_machine"])
            addends: dict[int, int] = {}
            for section in elf.iter_sections():
                if not isinstance(section, RelocationSection) or not section.is_RELA():
                    continue
                for reloc in section.iter_relocations():
                    if reloc["r_info_type"] == relative:
                        addends[reloc["r_offset"]] = reloc["r_addend"]
            return addends
    except Exception:  # a damaged relocation table only costs the warning, never the write
        return {}
