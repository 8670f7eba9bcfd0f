"""Parser for GNU ld map files (``-Wl,-Map=FILE``, written with ``LANG=C``).

It reads the "Memory Configuration" table (regions with origin, length and attributes) and the
"Linker script and memory map" part: output sections (address, size, load address), the input
sections inside them with their object file or ``archive(member)``, symbols (address + name
lines) and ``*fill*`` gaps. Long section names that wrap onto their own line, 8- or 16-digit
addresses and ``(size before relaxing)`` lines are handled. Lines it does not understand are
skipped; a file with neither heading raises ``MapFileError``, so a caller can warn and go on
with the ELF alone.
"""

from __future__ import annotations

import re
from bisect import bisect_right
from dataclasses import dataclass, field
from pathlib import Path

from .input_files import MAX_MAP_FILE_BYTES, InputFileError, read_bounded


class MapFileError(ValueError):
    """The file is not a GNU ld map file (or not readable as one)."""


@dataclass(frozen=True)
class MemoryRegion:
    name: str
    origin: int
    length: int
    attributes: str

    def contains(self, address: int) -> bool:
        return self.origin <= address < self.origin + self.length


@dataclass(frozen=True)
class InputSection:
    name: str
    address: int
    size: int
    source: str  # object file, or "archive(member)"


@dataclass
class OutputSection:
    name: str
    address: int
    size: int
    load_address: int | None = None
    inputs: list[InputSection] = field(default_factory=list)
    fill: int = 0  # bytes of *fill* inside


@dataclass
class MapFile:
    regions: list[MemoryRegion] = field(default_factory=list)
    sections: list[OutputSection] = field(default_factory=list)
    symbols: dict[str, int] = field(default_factory=dict)
    skipped_lines: int = 0
    warnings: list[str] = field(default_factory=list)  # e.g. the file looks cut short

    def region_of(self, address: int) -> MemoryRegion | None:
        for region in self.regions:
            if region.name != "*default*" and region.contains(address):
                return region
        return None

    def section_of(self, address: int) -> OutputSection | None:
        for section in self.sections:
            if section.size and section.address <= address < section.address + section.size:
                return section
        return None

    def input_of(self, address: int) -> InputSection | None:
        section = self.section_of(address)
        if section is None:
            return None
        inputs = section.inputs
        starts = [i.address for i in inputs]
        index = bisect_right(starts, address) - 1
        for i in range(index, max(index - 4, -1), -1):
            candidate = inputs[i]
            if candidate.address <= address < candidate.address + candidate.size:
                return candidate
        return None


_HEX = r"0x([0-9a-fA-F]+)"
_REGION = re.compile(rf"^(\S+)\s+{_HEX}\s+{_HEX}(?:\s+(\S+))?\s*$")
_OUTPUT = re.compile(rf"^([^\s*][^\s]*)\s+{_HEX}\s+{_HEX}(?:\s+load address {_HEX})?\s*$")
_OUTPUT_NAME = re.compile(r"^([.A-Za-z_][^\s]*)\s*$")
_INPUT = re.compile(rf"^ ([^\s*][^\s]*)\s+{_HEX}\s+{_HEX}\s*(.*)$")
_INPUT_NAME = re.compile(r"^ ([.A-Za-z_][^\s]*)\s*$")
_CONTINUATION = re.compile(rf"^\s+{_HEX}\s+{_HEX}\s*(.*)$")
_FILL = re.compile(rf"^ \*fill\*\s+{_HEX}\s+{_HEX}")
_SYMBOL = re.compile(rf"^\s+{_HEX}\s+([A-Za-z_.$][\w.$@]*)\s*$")


def parse_map_file(path: str | Path) -> MapFile:
    """Read and parse a map file; raise ``MapFileError`` if it is not one."""
    try:
        text = read_bounded(path, MAX_MAP_FILE_BYTES, "map file").decode("utf-8", "replace")
    except InputFileError as exc:
        raise MapFileError(str(exc)) from None
    return parse_map_text(text, str(path))


def parse_map_text(text: str, origin: str = "<map>") -> MapFile:
    if "Linker script and memory map" not in text and "Memory Configuration" not in text:
        raise MapFileError(f"{origin} is not a GNU ld map file (no memory map heading)")
    result = MapFile()
    lines = text.splitlines()
    state = "preamble"
    current: OutputSection | None = None
    wrapped_output: str | None = None
    wrapped_input: str | None = None
    for line in lines:
        if line.startswith("Memory Configuration"):
            state = "memory"
            continue
        if line.startswith("Linker script and memory map"):
            state = "script"
            continue
        if line.startswith("Cross Reference Table"):
            state = "done"
            continue
        if state == "memory":
            match = _REGION.match(line)
            if match and match.group(1) != "Name":
                result.regions.append(
                    MemoryRegion(
                        match.group(1),
                        int(match.group(2), 16),
                        int(match.group(3), 16),
                        match.group(4) or "",
                    )
                )
            continue
        if state != "script":
            continue
        if wrapped_output is not None:
            match = _CONTINUATION.match(line)
            name, wrapped_output = wrapped_output, None
            if match:
                current = _new_output(result, name, match.group(1), match.group(2), match.group(3))
                continue
        if wrapped_input is not None:
            match = _CONTINUATION.match(line)
            name, wrapped_input = wrapped_input, None
            if match and current is not None:
                current.inputs.append(
                    InputSection(
                        name, int(match.group(1), 16), int(match.group(2), 16),
                        match.group(3).strip(),
                    )
                )
                continue
        if not line.strip():
            continue
        if not line[0].isspace():
            match = _OUTPUT.match(line)
            if match:
                current = _new_output(
                    result, match.group(1), match.group(2), match.group(3),
                    f"load address 0x{match.group(4)}" if match.group(4) else "",
                )
                continue
            match = _OUTPUT_NAME.match(line)
            if match:
                wrapped_output = match.group(1)
                continue
            if not line.startswith(("LOAD ", "OUTPUT(", "START GROUP", "END GROUP")):
                result.skipped_lines += 1
            continue
        match = _FILL.match(line)
        if match:
            if current is not None:
                current.fill += int(match.group(2), 16)
            continue
        match = _INPUT.match(line)
        if match:
            if current is not None:
                current.inputs.append(
                    InputSection(
                        match.group(1), int(match.group(2), 16), int(match.group(3), 16),
                        match.group(4).strip(),
                    )
                )
            continue
        match = _INPUT_NAME.match(line)
        if match:
            wrapped_input = match.group(1)
            continue
        match = _SYMBOL.match(line)
        if match:
            result.symbols.setdefault(match.group(2), int(match.group(1), 16))
            continue
    for section in result.sections:
        section.inputs.sort(key=lambda i: i.address)
    # ld writes OUTPUT(...) after the last allocated output section, and ends the file with a
    # newline: without either, the file was cut short and addresses past the cut are unknown.
    if state == "preamble" or "\nOUTPUT(" not in text or not text.endswith("\n"):
        result.warnings.append(
            f"{origin} looks truncated (it does not end as a GNU ld map file does); "
            "regions and objects past the cut are unknown"
        )
    return result


def _new_output(result: MapFile, name: str, address: str, size: str, rest: str) -> OutputSection:
    load = re.search(_HEX, rest) if "load address" in rest else None
    section = OutputSection(
        name, int(address, 16), int(size, 16), int(load.group(1), 16) if load else None
    )
    result.sections.append(section)
    return section


def cross_check(
    map_file: MapFile,
    elf_sections: dict[str, tuple[int, int]],
    elf_symbols: dict[str, int],
) -> list[str]:
    """Differences between a map file and an ELF that show they come from different builds."""
    problems: list[str] = []
    for section in map_file.sections:
        elf = elf_sections.get(section.name)
        if elf is None or section.size == 0:
            continue
        if elf != (section.address, section.size):
            problems.append(
                f"section {section.name}: map says 0x{section.address:x}+{section.size}, "
                f"ELF says 0x{elf[0]:x}+{elf[1]}"
            )
    for name, address in map_file.symbols.items():
        elf_address = elf_symbols.get(name)
        if elf_address is not None and elf_address != address:
            problems.append(f"symbol {name}: map 0x{address:x}, ELF 0x{elf_address:x}")
    return problems
