"""The loaded firmware image: its variables, their types, and nodes reached by C access path.

``Program.load`` reads an ELF (and optionally its GNU ld map file), takes the variable list from
the persistent cache or from a fresh ``dwarf_scan``, and attaches sections, regions and the
map's cross-check warnings. Types are resolved only when asked for (``dwarf_dies``); a
``Node`` is one object reached by a path such as ``g_robot.legs[1].pid[0].kd`` (function statics
``func::name``, colliding file statics ``file.c::name``), and ``children``/``leaves`` expand it
lazily, so a 100,000-element array costs nothing until its elements are listed. A path that
follows a pointer (``p->x``, ``*p``, ``p[3]``) needs the pointer's value, so ``resolve`` takes a
``follow`` callback that a ``Session`` supplies; ``pointee`` builds the node a pointer value
points to. Incomplete struct types are completed from another unit's definition on first use.
Every problem with the input files is an ``IntrospectError`` with a one-line message.
"""

from __future__ import annotations

import bisect
import mmap
import os
import struct
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from . import cache
from .cache_records import decode_definitions, decode_listing, decode_summaries
from .elf_file import ElfFile, ElfFormatError
from .input_files import InputFileError, open_regular
from .navigation import Navigation
from .node import IntrospectError, Node
from .symbols import (
    Section,
    Variable,
    build_variables,
    discard_unplaced,
    import_aliases,
    unique_aliases,
)
from .types import CType, TypeResolver
from .values import Codec

if TYPE_CHECKING:  # the DWARF readers and the map parser are imported when first needed
    from .dwarf_forms import DebugSections
    from .dwarf_type_index import TypeDefinitions
    from .mapfile import MemoryRegion

SHF_WRITE = 0x1
SHF_ALLOC = 0x2
SHT_NOBITS = 8
EM_386 = 3
EM_X86_64 = 62


class Program(Navigation):
    """An ELF image with its variables; see the module docstring."""

    def __init__(self) -> None:
        self.path = Path()
        self.map_path: Path | None = None
        self.variables: list[Variable] = []
        self.by_name: dict[str, Variable] = {}
        self.sections: list[Section] = []
        self._symbols: dict[str, int] | None = None
        self._names_at: dict[int, list[str]] | None = None
        self._object_symbols: dict[str, int] = {}
        self._sizes_at: dict[int, dict[str, int]] = {}  # object symbols' sizes by address
        self.build_id: bytes = b""
        self.byte_order = "little"
        self.address_size = 8
        self.warnings: list[str] = []
        self.from_cache = False
        self._content: Any = b""
        self._elf: Any = None
        self._unit_offsets: list[int] = []
        self._resolver: TypeResolver | None = None
        self._cache_key: str | None = None
        self._aliases: dict[str, Variable] | None = None
        self._dwarf_sections: DebugSections | None = None
        self.imported_names: dict[str, str] = {}  # C++ imports: alias -> variable name
        self.codec = Codec("little")

    # ----- loading -----
    @classmethod
    def load(
        cls, path: str | Path, map_path: str | Path | None = None, use_cache: bool = True
    ) -> Program:
        program = cls()
        program.path = Path(path)
        try:
            program._content = _map_file(program.path)
        except InputFileError as exc:
            raise IntrospectError(str(exc)) from None
        except OSError as exc:
            raise IntrospectError(f"cannot read {path}: {exc.strerror}") from None
        try:
            program._elf = ElfFile(program._content)
            program._read_headers()
        except ElfFormatError as exc:
            raise IntrospectError(f"{path} is not a usable ELF file: {exc}") from None
        key = cache.cache_key(program.path, program._content, program.build_id or None)
        program._cache_key = key if use_cache else None
        cached, warning = cache.load(key, decode_listing) if use_cache else (None, None)
        if warning:
            program.warnings.append(warning)
        if cached is not None:
            program._unit_offsets, program.variables, program.imported_names = cached
            program.from_cache = True
        else:
            program._scan()
            if use_cache:
                cache.store(
                    key,
                    {
                        "units": program._unit_offsets,
                        "variables": [v.to_tuple() for v in program.variables],
                        "imports": sorted(program.imported_names.items()),
                    },
                )
        regions = program._attach_map(Path(map_path)) if map_path is not None else []
        program._discard_unplaced(regions)
        program.by_name = {v.name: v for v in program.variables}
        return program

    def _read_headers(self) -> None:
        elf = self._elf
        self.byte_order = "little" if elf.little_endian else "big"
        self.address_size = 8 if elf.elfclass == 64 else 4
        self.codec = Codec(self.byte_order, x87_long_double=elf.machine in (EM_X86_64, EM_386))
        for section in elf.sections:
            if section.flags & SHF_ALLOC and section.size > 0:
                self.sections.append(
                    Section(
                        section.name,
                        section.address,
                        section.size,
                        bool(section.flags & SHF_WRITE),
                        section.type == SHT_NOBITS,
                        section.offset,
                    )
                )
        self.build_id = elf.build_id()

    # The symbol table is read on first use only: a warm load from the cache never needs it.
    @property
    def symbols(self) -> dict[str, int]:
        if self._symbols is None:
            try:
                self._symbols = self._read_symbols()
            except Exception as exc:  # a damaged symbol or string table
                raise IntrospectError(
                    f"{self.path}: the symbol table is damaged: {type(exc).__name__}: {exc}"
                ) from None
        return self._symbols

    @property
    def names_at(self) -> dict[int, list[str]] | None:
        _ = self.symbols
        return self._names_at

    @property
    def object_symbols(self) -> dict[str, int]:
        _ = self.symbols
        return self._object_symbols

    def _read_symbols(self) -> dict[str, int]:
        """Defined symbols by name, read with ``struct`` (fast on big tables)."""
        elf = self._elf
        symtab = elf.section_by_name(".symtab") or elf.section_by_name(".dynsym")
        if symtab is None:
            return {}  # stripped: addresses are checked against sections only
        strtab = elf.data(elf.sections[symtab.link])
        data = elf.data(symtab)
        order = "<" if self._elf.little_endian else ">"
        if self._elf.elfclass == 64:
            fmt, entry = order + "IBBHQQ", 24
            fields = lambda t: (t[0], t[1], t[3], t[4], t[5])  # noqa: E731
        else:
            fmt, entry = order + "IIIBBH", 16
            fields = lambda t: (t[0], t[3], t[5], t[1], t[2])  # noqa: E731
        result: dict[str, int] = {}
        names_at: dict[int, list[str]] = {}
        self._names_at = names_at
        usable = len(data) - len(data) % entry
        for raw in struct.iter_unpack(fmt, data[:usable]):
            name_offset, info, shndx, value, size = fields(raw)
            if shndx == 0 or name_offset == 0 or name_offset >= len(strtab):
                continue
            end = strtab.find(b"\0", name_offset)
            name = strtab[name_offset : end if end >= 0 else None].decode("utf-8", "replace")
            is_global = info >> 4 in (1, 2)
            if info & 0xF in (0, 1, 6):  # NOTYPE, OBJECT, TLS: what a variable can be
                names_at.setdefault(value, []).append(name)
                if info & 0xF == 1:
                    self._object_symbols.setdefault(name, value)
                    if size:
                        self._sizes_at.setdefault(value, {})[name] = size
            if is_global or name not in result:
                result[name] = value
        if symtab.name != ".symtab":
            self._names_at = None  # .dynsym lacks the statics: it cannot vouch for them
        return result

    def _debug_sections(self) -> DebugSections:
        """The DWARF sections' bytes, read once (the scans and the DIE reader share them)."""
        if self._dwarf_sections is None:
            self._dwarf_sections = self._read_debug_sections()
        return self._dwarf_sections

    def _read_debug_sections(self) -> DebugSections:
        from .dwarf_forms import DebugSections

        elf = self._elf

        def data(name: str) -> bytes:
            section = elf.section_by_name(name)
            return elf.data(section) if section is not None else b""

        info = data(".debug_info")
        if not info:
            raise IntrospectError(
                f"{self.path} has no DWARF debug info (.debug_info); rebuild it with -g"
            )
        return DebugSections(
            info,
            data(".debug_abbrev"),
            data(".debug_str"),
            data(".debug_line_str"),
            data(".debug_str_offsets"),
            data(".debug_addr"),
            elf.little_endian,
        )

    def _scan(self) -> None:
        from .dwarf_forms import DwarfFormatError
        from .dwarf_scan import scan

        try:
            sections = self._debug_sections()
        except IntrospectError:
            raise
        except Exception as exc:  # a damaged section table or compressed section
            raise IntrospectError(f"{self.path}: cannot read the debug sections: {exc}") from None
        try:
            result = scan(sections)
        except DwarfFormatError as exc:
            raise IntrospectError(f"{self.path}: {exc}") from None
        self._unit_offsets = [u.offset for u in result.units]
        self.variables = build_variables(
            result, self.sections, self.symbols, self._lookup_die, self.names_at
        )
        self.imported_names = dict(import_aliases(result, self.variables))

    def _lookup_die(self, offset: int) -> tuple[str | None, int | None]:
        try:
            die = self.resolver.die_at(offset)
            name = die.attributes.get("DW_AT_name")
            type_offset = (
                die.get_DIE_from_attribute("DW_AT_type").offset
                if "DW_AT_type" in die.attributes
                else None
            )
        except Exception:  # a dangling link in damaged DWARF: the variable stays unnamed
            return None, None
        value = name
        if isinstance(value, bytes):
            value = value.decode("utf-8", "replace")
        return value, type_offset

    def _attach_map(self, map_path: Path) -> list[MemoryRegion]:
        """Regions, sections and input files from the map file; its memory regions."""
        from .mapfile import MapFileError, cross_check, parse_map_file

        try:
            map_file = parse_map_file(map_path)
        except MapFileError as exc:
            self.warnings.append(f"map file ignored: {exc}")
            return []
        self.map_path = map_path
        self.warnings.extend(f"map file: {warning}" for warning in map_file.warnings)
        elf_sections = {s.name: (s.address, s.size) for s in self.sections}
        problems = cross_check(map_file, elf_sections, self.object_symbols)
        if problems:
            self.warnings.append(
                f"ELF and map file look like different builds ({len(problems)} differences; "
                f"first: {problems[0]})"
            )
        for var in self.variables:
            if var.address is None:
                continue
            region = map_file.region_of(var.address)
            var.region = region.name if region else None
            piece = map_file.input_of(var.address)
            var.input_object = piece.source if piece else None
            if var.section is None:
                section = map_file.section_of(var.address)
                var.section = section.name if section else None
        return [r for r in map_file.regions if r.name != "*default*"]

    def _discard_unplaced(self, regions: list[MemoryRegion]) -> None:
        """The discard rule's second half (``symbols.discard_unplaced``): nothing of the ELF
        or the map holds the address and no symbol sits there."""
        spans = sorted([(s.address, s.address + s.size) for s in self.sections]
                       + [(a, a + n) for a, n in self._elf.load_segments]
                       + [(r.origin, r.origin + r.length) for r in regions])
        merged: list[list[int]] = []
        for low, high in spans:
            if merged and low <= merged[-1][1]:
                merged[-1][1] = max(merged[-1][1], high)
            else:
                merged.append([low, high])
        starts = [low for low, _ in merged]

        def placed(address: int) -> bool:
            index = bisect.bisect_right(starts, address) - 1
            return index >= 0 and address < merged[index][1]

        values: set[int] | None = None

        def symbol_at(address: int) -> bool:
            nonlocal values
            if values is None:
                # ARM's mapping symbols ($d, $t, $a.12) mark every piece of data, dead or not.
                named = self.names_at or {v: [n] for n, v in self.symbols.items()}
                values = {a for a, names in named.items()
                          if any(not n.startswith("$") for n in names)}
            return address in values

        discard_unplaced(self.variables, placed, symbol_at)

    # ----- memory image -----
    def section_bytes(self, section: Section) -> bytes:
        if section.nobits:
            return bytes(section.size)
        elf_section = self._elf.section_by_name(section.name)
        data = self._elf.data(elf_section) if elf_section is not None else b""
        return data[: section.size].ljust(section.size, b"\0")

    # ----- types and nodes -----
    @property
    def resolver(self) -> TypeResolver:
        if self._resolver is None:
            from .dwarf_dies import DieReader  # here: a warm listing never needs it

            try:
                dies = DieReader(self._debug_sections(), self._unit_offsets)
            except IntrospectError:
                raise
            except Exception as exc:  # a damaged section table or compressed section
                raise IntrospectError(f"{self.path}: cannot read DWARF: {exc}") from None
            self._resolver = TypeResolver(
                dies, self.byte_order == "little", self._unit_offsets, self._type_definitions
            )
        return self._resolver

    def _type_definitions(self) -> TypeDefinitions:
        """The index of struct/union/enum definitions, from the cache or one scan."""
        from .dwarf_forms import DwarfFormatError
        from .dwarf_type_index import scan_type_definitions

        key = None if self._cache_key is None else f"{self._cache_key}-types"
        if key is not None:
            cached, warning = cache.load(key, decode_definitions)
            if warning:
                self.warnings.append(warning)
            if cached is not None:
                return cached
        try:
            definitions = scan_type_definitions(self._debug_sections())
        except (DwarfFormatError, IntrospectError):
            return {}  # damaged DWARF: declarations simply stay incomplete
        if key is not None:
            cache.store(key, [[kind, name, entries]
                              for (kind, name), entries in definitions.items()])
        return definitions

    def complete(self, ctype: CType) -> CType:
        """``ctype`` without typedefs and qualifiers, completed if it was a declaration, with
        its members read (they are read on first use; damaged ones are an ``IntrospectError``).
        """
        stripped = ctype.strip()
        with _reading_types(stripped):
            if stripped.incomplete:
                self.resolver.complete(stripped)
            if stripped.kind in ("struct", "union"):
                for member in stripped.members:  # and those of anonymous members, and bases
                    if member.name is None or member.is_base:
                        self.complete(member.type)
        return stripped

    def type_of(self, var: Variable) -> CType:
        try:
            ctype = self.resolver.get(var.type_offset)
            stripped = ctype.strip()
            if stripped.incomplete:  # a variable declared with an incomplete type
                self.resolver.complete(stripped)
            if stripped.kind == "array" and stripped.count is None and var.address is not None:
                return self._bounded(var, ctype)
            return ctype
        except IntrospectError:
            raise
        except Exception as exc:  # damaged type DIEs: report, do not crash
            raise IntrospectError(f"cannot read the type of {var.name}: {exc}") from None

    def _bounded(self, var: Variable, ctype: CType) -> CType:
        """``T []`` with its count from the size of the ELF symbol at the variable's address
        (the definition had no debug info, or none with a bound): ``size / sizeof(T)``."""
        stripped = ctype.strip()
        element = stripped.target.byte_size if stripped.target is not None else None
        sizes = self._sizes_at.get(var.address or 0, {}) if self.symbols is not None else {}
        size = sizes.get(var.c_name)  # only its own symbol: a linker label may share the address
        if not element or not size or size % element:
            return ctype
        bounded = CType("array", target=stripped.target, count=size // element)
        if ctype is stripped:
            return bounded
        # Keep the qualifiers and typedefs above the array ("const T [n]").
        if ctype.kind == "qual":
            return CType("qual", qualifiers=ctype.qualifiers, target=bounded)
        return bounded

    def type_summaries(self) -> list[tuple[str, int | None, bool]]:
        """(type as spelled, byte size, whether the type is const) of every variable, in the
        order of ``variables``: what a listing shows. Kept in the cache beside the variables,
        so that a warm listing builds no type at all. ``IntrospectError`` for a damaged type."""
        key = None if self._cache_key is None else f"{self._cache_key}-listing"
        if key is not None:
            cached, warning = cache.load(key, decode_summaries)
            if warning:
                self.warnings.append(warning)
            if cached is not None and len(cached) == len(self.variables):
                return cached
        summaries = []
        for var in self.variables:
            ctype = self.type_of(var)
            summaries.append((ctype.spell(), ctype.byte_size, ctype.is_read_only))
        if key is not None:
            cache.store(key, summaries)
        return summaries

    def node(self, var: Variable) -> Node:
        return Node(var.name, var.address, self.type_of(var), var)

    def variable_named(self, name: str) -> Variable | None:
        """The variable of a unique name, or of a shorter name that is unique in the program:
        the unqualified C++ name (``var`` for ``ns::inner::var``) or a function static without
        the function's signature (``file2func1::var`` if only one overload has one)."""
        found = self.by_name.get(name)
        if found is not None:
            return found
        imported = self.imported_names.get(name)
        if imported is not None and imported in self.by_name:
            return self.by_name[imported]
        if self._aliases is None:
            self._aliases = unique_aliases(self.variables, self.by_name)
        return self._aliases.get(name)

    def search(
        self, pattern: str, max_elements: int = 256, descend_into_matches: bool = True
    ) -> Iterator[Node]:
        """Nodes at any depth whose path matches ``pattern``, lazily (see ``search.search``)."""
        from .search import search  # search builds on this module

        return search(self, pattern, max_elements, descend_into_matches)

@contextmanager
def _reading_types(ctype: CType) -> Iterator[None]:
    try:
        yield
    except IntrospectError:
        raise
    except Exception as exc:  # damaged member DIEs, read lazily: report, do not crash
        raise IntrospectError(f"cannot read the members of {ctype.spell()}: {exc}") from None


def _map_file(path: Path) -> Any:
    """The file's bytes, memory-mapped so that only the pages actually read are loaded; a
    file that is not a regular one (a FIFO would block, a device never end) is refused."""
    fd = open_regular(path)
    try:
        if os.fstat(fd).st_size == 0:
            return b""
        return mmap.mmap(fd, 0, access=mmap.ACCESS_READ)
    finally:
        os.close(fd)  # the mapping keeps its own reference to the file

