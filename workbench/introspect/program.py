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

import mmap
import os
import re
import struct
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from . import access_path, cache
from .cache_records import decode_definitions, decode_listing, decode_summaries
from .dwarf_forms import DebugSections, DwarfFormatError
from .dwarf_scan import scan
from .dwarf_type_index import TypeDefinitions, scan_type_definitions
from .elf_file import ElfFile, ElfFormatError
from .mapfile import MapFileError, cross_check, parse_map_file
from .symbols import Section, Variable, build_variables, import_aliases, unique_aliases
from .types import CType, Member, TypeResolver
from .values import Codec

SHF_WRITE = 0x1
SHF_ALLOC = 0x2
SHT_NOBITS = 8
EM_386 = 3
EM_X86_64 = 62


class IntrospectError(Exception):
    """An input file cannot be used (not an ELF, no debug info, corrupt), or a path is unknown."""


@dataclass
class Node:
    """One object of the program: a variable or a part of one."""

    path: str
    # ELF address of the object (of the containing byte for a bitfield). For an object reached
    # through a pointer it is the pointer's run-time value minus the session's load bias, so
    # that ``address + bias`` is the run-time address for every node alike.
    address: int | None
    type: CType
    variable: Variable
    bit_offset: int | None = None
    bit_size: int | None = None
    # A C++ base class subobject: its members' paths extend this (``obj.x``, not
    # ``obj.Base.x``), since a base's members are reached as the derived object's own.
    member_prefix: str | None = None
    hidden: frozenset[str] = frozenset()  # base members the derived class hides by name

    @property
    def size(self) -> int | None:
        return self.type.byte_size

    @property
    def is_bitfield(self) -> bool:
        return self.bit_size is not None

    @property
    def through_pointer(self) -> bool:
        """Whether the node was reached by following a pointer (its address is a run-time one)."""
        return self.variable.storage == INDIRECT


INDIRECT = "indirect"  # storage of the pseudo-variable behind a followed pointer

# Follows a pointer node: returns the node it points to, ``index`` elements further on.
Follow = Callable[[Node, int], Node]


class Program:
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
        program.by_name = {v.name: v for v in program.variables}
        if map_path is not None:
            program._attach_map(Path(map_path))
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

    def _attach_map(self, map_path: Path) -> None:
        try:
            map_file = parse_map_file(map_path)
        except MapFileError as exc:
            self.warnings.append(f"map file ignored: {exc}")
            return
        self.map_path = map_path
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

    def resolve(self, path: str, follow: Follow | None = None) -> Node:
        """The node at a C access path; raise ``IntrospectError`` if there is none.

        Steps through a pointer (``->``, unary ``*``, indexing a pointer) call ``follow``; without
        one (no target to read the pointer from) such a path is an error.
        """
        text = path.strip()
        try:
            steps = access_path.parse(text, lambda name: self.variable_named(name) is not None)
        except access_path.AccessPathError as exc:
            message = str(exc)
            if message.startswith("no variable named"):
                message += self._did_you_mean(text)
            raise IntrospectError(message) from None
        first = self.variable_named(steps[0].name)
        assert first is not None  # the parser only accepts names variable_named knows
        node = self.node(first)
        for step in steps[1:]:
            if step.op == "member":
                node = self._member(node, step.name)
            elif step.op == "index" and node.type.strip().kind != "pointer":
                node = self._element(node, step.index)
            else:
                if follow is None:
                    raise IntrospectError(
                        f"{text!r} follows the pointer {node.path}: that needs a target to read "
                        "it from (Session.resolve)"
                    )
                if step.op == "index":
                    node = follow(node, step.index)
                elif step.op == "arrow":
                    node = self._member(follow(node, 0), step.name, arrow_from=node.path)
                else:
                    node = follow(node, 0)
        return node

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

    def _did_you_mean(self, text: str) -> str:
        head = re.split(r"[.\[\-()* ]", text.lstrip("*( "), maxsplit=1)[0]
        candidates = [v.name for v in self.variables if v.name.endswith(f"::{head}")][:5]
        return f" (did you mean {', '.join(candidates)}?)" if candidates else ""

    # ----- pointers -----
    def pointer_target(self, node: Node) -> CType:
        """The type a pointer node points to; ``IntrospectError`` if it cannot be followed."""
        pointer = node.type.strip()
        if pointer.kind != "pointer" or node.is_bitfield:
            raise IntrospectError(f"{node.path} is a {node.type.spell()}, not a pointer")
        target = pointer.target or CType("void")
        stripped = self.complete(target)
        if stripped.kind == "void":
            raise IntrospectError(
                f"{node.path} is a {node.type.spell()}: what it points to has no type to show"
            )
        if stripped.kind == "function":
            raise IntrospectError(
                f"{node.path} is a function pointer ({node.type.spell()}); it cannot be followed"
            )
        if stripped.incomplete or target.byte_size is None:
            why = self.resolver.complete(stripped) or f"{stripped.spell()} has no known size"
            raise IntrospectError(f"{node.path} cannot be followed: {why}")
        return target

    def followable(self, node: Node) -> bool:
        """Whether ``node`` is a pointer whose target type is known (a tree may open it)."""
        try:
            self.pointer_target(node)
        except IntrospectError:
            return False
        return True

    def pointee(self, node: Node, value: int, bias: int = 0, index: int = 0) -> Node:
        """The object that pointer ``node``, holding run-time address ``value``, points to.

        ``index`` selects an element further on, as ``p[index]`` does; ``bias`` is the load
        bias of the session, subtracted so that the node's address is in ELF terms like every
        other node's. NULL is an error; whether the memory exists is for the target to say.
        """
        target = self.pointer_target(node)
        if value == 0:
            raise IntrospectError(f"{node.path} is NULL; there is nothing to follow")
        step = target.byte_size or 0
        # Pointer arithmetic wraps at the target's address width, as it does on the target.
        address = (value + index * step) % (1 << (8 * self.address_size))
        elf_address = address - bias
        path = f"{node.path}[{index}]" if index else f"(*{node.path})"
        pseudo = self._pointee_variable(node, path, elf_address, target)
        return Node(path, elf_address, target, pseudo)

    def _pointee_variable(self, node: Node, path: str, address: int, target: CType) -> Variable:
        """A pseudo-variable for the object behind a pointer: where it lives decides writes."""
        section = next((s for s in self.sections if s.contains(address)), None)
        origin = node.variable
        return Variable(
            path, path, address, None, origin.die_offset, origin.unit, INDIRECT, False,
            section=section.name if section else None,
            read_only=(section is not None and not section.writable) or target.is_read_only,
        )

    def _member(self, node: Node, name: str, arrow_from: str | None = None) -> Node:
        stripped = self.complete(node.type)
        if stripped.kind not in ("struct", "union"):
            raise IntrospectError(f"{node.path} is a {node.type.spell()}, not a struct or union")
        found = _find_member(stripped.members, name, 0)
        if found is None:
            raise IntrospectError(f"{node.type.spell()} has no member {name!r}")
        member, extra = found
        path = f"{arrow_from}->{name}" if arrow_from is not None else f"{node.path}.{name}"
        return self._member_node(node, member, extra, path)

    def _member_node(self, node: Node, member: Member, extra: int, path: str) -> Node:
        address = None if node.address is None else node.address + extra + member.offset
        if member.bit_size is not None and member.data_bit_offset is not None:
            return Node(path, address, member.type, node.variable,
                        member.data_bit_offset % 8, member.bit_size)
        if member.is_base:
            own = self.complete(node.type).members
            hidden = node.hidden | {m.name for m in own if m.name and not m.is_base}
            return Node(path, address, member.type, node.variable,
                        member_prefix=node.member_prefix or node.path, hidden=frozenset(hidden))
        return Node(path, address, member.type, node.variable)

    def _element(self, node: Node, index: int) -> Node:
        stripped = node.type.strip()
        if stripped.kind != "array" or stripped.target is None:
            raise IntrospectError(f"{node.path} is a {node.type.spell()}, not an array")
        if index < 0 or (stripped.count is not None and index >= stripped.count):
            raise IntrospectError(f"index {index} out of range for {node.path} "
                                  f"({stripped.count} elements)")
        element = stripped.target
        step = element.byte_size or 0
        address = None if node.address is None else node.address + index * step
        return Node(f"{node.path}[{index}]", address, element, node.variable)

    def children(self, node: Node, max_elements: int = 256) -> list[Node]:
        """The direct parts of a node (members, or the first ``max_elements`` elements)."""
        stripped = self.complete(node.type)
        if stripped.kind in ("struct", "union"):
            result: list[Node] = []
            prefix = node.member_prefix or node.path
            for member, extra, path in _flatten_members(stripped.members, prefix, 0):
                if member.is_base or member.name in node.hidden:
                    path = f"{node.path}.{member.name}"
                result.append(self._member_node(node, member, extra, path))
            return result
        if stripped.kind == "array" and stripped.count is not None:
            return [self._element(node, i) for i in range(min(stripped.count, max_elements))]
        return []

    def leaves(self, node: Node, max_elements: int = 256) -> Iterator[Node]:
        """Every scalar, enum, pointer or bitfield inside ``node``, depth first."""
        stack = [node]
        while stack:
            current = stack.pop()
            kind = current.type.strip().kind
            if kind in ("struct", "union", "array"):
                stack.extend(reversed(self.children(current, max_elements)))
            elif kind not in ("void", "function"):
                yield current


@contextmanager
def _reading_types(ctype: CType) -> Iterator[None]:
    try:
        yield
    except IntrospectError:
        raise
    except Exception as exc:  # damaged member DIEs, read lazily: report, do not crash
        raise IntrospectError(f"cannot read the members of {ctype.spell()}: {exc}") from None


def _map_file(path: Path) -> Any:
    """The file's bytes, memory-mapped so that only the pages actually read are loaded."""
    with open(path, "rb") as handle:
        if os.fstat(handle.fileno()).st_size == 0:
            return b""
        return mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_READ)


def _find_member(members: list[Member], name: str, extra: int) -> tuple[Member, int] | None:
    """A member by name, looking through anonymous struct/union members as C does, and
    through C++ base classes (the derived class's own member of a name hides a base's)."""
    for member in members:
        if member.name == name and not member.is_base:
            return member, extra
    for member in members:
        if member.name == name:
            return member, extra  # the base subobject itself, by its class name
    for member in members:
        if (member.name is None or member.is_base) and member.type.strip().kind in (
            "struct", "union"
        ):
            found = _find_member(member.type.strip().members, name, extra + member.offset)
            if found is not None:
                return found
    return None


def _flatten_members(
    members: list[Member], path: str, extra: int
) -> Iterator[tuple[Member, int, str]]:
    for member in members:
        if member.name is None and member.type.strip().kind in ("struct", "union"):
            yield from _flatten_members(member.type.strip().members, path, extra + member.offset)
        elif member.name is not None:
            yield member, extra, f"{path}.{member.name}"
