"""From raw scan records to the list of variables a user sees, with unique readable names.

This is where the DWARF pitfalls are settled: a defining DIE takes its name and type from the
declaration it completes (``DW_AT_specification`` / ``DW_AT_abstract_origin``) unless it carries
its own, more complete type; declarations that some unit defines are dropped, those nobody
defines stay as variables without storage (or take their address from the symbol table);
storage comes from the DWARF address alone (a memory-mapped register with no symbol is real),
except that a linker's tombstone address (``--gc-sections`` leaves ``DW_OP_addr 0`` behind, and
0 is real memory on many MCUs) with no symbol of the variable there means it was dropped, and so
does an address outside every loadable segment and every memory region the map file names with
no symbol there (``discard_unplaced``, applied at each load since the map is not cached);
function statics are named ``function::name``; and when names still collide, a global keeps its
plain name while the file statics that share it are prefixed with their file, ``file.c::name``
(then with the unit's full path, then its DIE, should that not be enough). Names therefore
depend only on the build, not on the order in which units happen to be listed. C++ names are
qualified: demangled from the linkage name where there is one (``ns::var``, ``Class::member``,
``Holder<int>::made``, function statics ``f(int)::var`` told apart by signature), else built
from the namespaces and classes DWARF nests the DIE in.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

from .cache import expect

if TYPE_CHECKING:  # a listing from the cache needs neither the scanner nor the demangler
    from .dwarf_scan import RawVariable, ScanResult

# Addresses a linker writes into DWARF for an object it dropped: GNU ld and lld write 0, some
# tools all-ones (-1) or all-ones minus one (-2, for ranges); masked to the address width below.
_TOMBSTONES = (0, -1, -2)


@dataclass(frozen=True)
class Section:
    name: str
    address: int
    size: int
    writable: bool
    nobits: bool
    file_offset: int

    def contains(self, address: int) -> bool:
        return self.address <= address < self.address + self.size


@dataclass
class Variable:
    """One variable with static storage (or a declared one without storage)."""

    name: str  # unique, readable: "x", "func::x", "file.c::x"
    c_name: str  # the identifier as written
    address: int | None  # ELF (link-time) address; None without storage
    type_offset: int | None
    die_offset: int
    unit: str  # compile unit name (source file)
    storage: str  # static, none, tls, const, discarded, extern
    external: bool
    function: str | None = None
    section: str | None = None
    read_only: bool = False
    region: str | None = None  # from the map file: memory region
    input_object: str | None = None  # from the map file: object or archive(member)

    def to_tuple(self) -> tuple:
        return (
            self.name, self.c_name, self.address, self.type_offset, self.die_offset, self.unit,
            self.storage, self.external, self.function, self.section, self.read_only,
        )

    @classmethod
    def from_tuple(cls, t: tuple | list) -> Variable:
        """The inverse of ``to_tuple``; ``CacheShapeError`` if ``t`` does not have its shape."""
        # One set lookup of the fields' types (a warm load checks thousands of records).
        expect(type(t) in (list, tuple) and tuple(map(type, t)) in _RECORD_SHAPES,
               "variable record")
        return cls(*t)


_OPT_STR = (str, type(None))
_OPT_INT = (int, type(None))
# The type of each field of ``to_tuple``, checked when a record comes back from the cache.
_RECORD_TYPES = ((str,), (str,), _OPT_INT, _OPT_INT, (int,), (str,), (str,), (bool,), _OPT_STR,
                 _OPT_STR, (bool,))
_RECORD_SHAPES = frozenset(itertools.product(*_RECORD_TYPES))


NameLookup = Callable[[int], tuple[str | None, int | None]]


def build_variables(
    scan: ScanResult,
    sections: Iterable[Section],
    symbol_addresses: dict[str, int],
    lookup_die: NameLookup,
    names_at: dict[int, list[str]] | None = None,
) -> list[Variable]:
    """Resolve, validate and name the scan's variables.

    ``names_at`` maps addresses to the symbol names there (None when the ELF has no symbol
    table): an address inside a section but without a symbol of the variable's name is a
    discarded variable whose address happens to be valid memory (0 on a Cortex-M is flash).
    ``symbol_addresses`` maps global object names of the ELF symbol table to their values (for
    declared-only variables defined by code without debug info); ``lookup_die`` reads a DIE's
    name and type offset for the rare links the scan could not resolve itself.
    """
    allocated = sorted((s for s in sections if s.size > 0), key=lambda s: s.address)
    starts = [s.address for s in allocated]
    from .demangle import demangle_all

    units = scan.units
    demangled = demangle_all(_linkage_names(scan))
    defined_names: set[str] = set()
    pending: list[tuple[RawVariable, str, int | None, str | None, bool, str | None, str]] = []
    for raw in scan.variables:
        name, type_offset, external = raw.name, raw.type_offset, raw.external
        linkage, scope = raw.linkage, raw.scope
        linked = None
        if raw.spec_offset is not None:
            linked = scan.declarations.get(raw.spec_offset)
            # gcc puts DW_AT_external on the declaration, not on the defining DIE.
            external = external or bool(linked and linked[2])
            if linked and len(linked) > 3:
                linkage = linkage or linked[3]
                scope = scope or linked[4]
        if raw.spec_offset is not None and (name is None or type_offset is None):
            linked_name, linked_type = (linked[0], linked[1]) if linked else lookup_die(
                raw.spec_offset
            )
            name = name or linked_name
            # The defining DIE's own type wins: it is complete where the declaration may not be.
            type_offset = type_offset if type_offset is not None else linked_type
        if name is None:
            continue
        function = raw.function
        if raw.function_offset is not None:
            function = _function_name(scan, raw.function_offset, lookup_die, demangled)
        # C++: the qualified name, from the mangled name where there is one (it is what the
        # linker and gdb call the object), else from the namespaces DWARF nests the DIE in.
        qualified = demangled.get(linkage or "") if function is None else None
        if qualified is None:
            qualified = f"{scope}::{name}" if scope and function is None else name
        if not raw.declaration and external and function is None:
            # Only a global definition makes a declaration redundant: a file static of the same
            # name elsewhere is another object.
            defined_names.add(qualified)
        pending.append((raw, qualified, type_offset, function, external, linkage, name))

    # A declaration that a definition names by DW_AT_specification is that definition.
    specified = {raw.spec_offset for raw in scan.variables if raw.spec_offset is not None}
    variables: list[Variable] = []
    seen: set[tuple] = set()
    declared_only: dict[str, Variable] = {}
    mask = (1 << (8 * (units[0].address_size if units else 8))) - 1
    tombstones = {t & mask for t in _TOMBSTONES}
    for raw, name, type_offset, function, external, linkage, c_name in pending:
        unit_name = units[raw.unit_index].name if raw.unit_index < len(units) else "?"
        if raw.declaration:
            if (raw.die_offset in specified or name in defined_names or name in declared_only
                    or function is not None):
                continue
            address = symbol_addresses.get(linkage or name, symbol_addresses.get(name))
            storage = "static" if address is not None else "extern"
            declared_only[name] = Variable(
                name, c_name, address, type_offset, raw.die_offset, unit_name, storage, True
            )
            continue
        address = raw.address
        storage = raw.storage
        if storage == "static" and address is not None and _dropped(
            address, tombstones, starts, allocated, names_at, (c_name, linkage)
        ):
            storage, address = "discarded", None
        key = (function, name, raw.address, unit_name if not external else "")
        if key in seen:
            continue
        seen.add(key)
        display = f"{function}::{name}" if function else name
        variables.append(
            Variable(
                display, c_name, address, type_offset, raw.die_offset, unit_name, storage,
                external, function,
            )
        )
    variables.extend(declared_only.values())
    _make_unique(variables)
    for var in variables:
        if var.address is not None:
            section = _section_of(var.address, starts, allocated)
            if section is not None:
                var.section = section.name
                var.read_only = not section.writable
    return variables


def import_aliases(scan: ScanResult, variables: list[Variable]) -> list[tuple[str, str]]:
    """The other names C++ imports give variables: ``nsi::var`` after ``namespace nsi =
    ns::inner;``, ``origin`` after ``using ns::origin;``, ``var`` after ``using namespace
    ns::inner;`` (each within the scope the import appears in). Only names that one variable
    alone gets are kept, as (alias, variable name) pairs."""
    if not scan.imports:
        return []
    by_die: dict[int, Variable] = {v.die_offset: v for v in variables}
    for raw in scan.variables:  # a declaration that a definition specifies: the definition
        if raw.spec_offset is not None and raw.die_offset in by_die:
            by_die.setdefault(raw.spec_offset, by_die[raw.die_offset])
    found: dict[str, set[str]] = {}

    def add(scope: str, alias: str, name: str) -> None:
        found.setdefault(f"{scope}::{alias}" if scope else alias, set()).add(name)

    for scope, name, target, directive in scan.imports:
        namespace = scan.namespaces.get(target)
        if namespace is None:
            var = by_die.get(target)
            if var is not None and not directive:
                add(scope, name or var.c_name, var.name)
            continue
        prefix = namespace + "::"
        for var in variables:
            if var.name.startswith(prefix) and var.function is None:
                rest = var.name[len(prefix):]
                add(scope, f"{name}::{rest}" if name and not directive else rest, var.name)
    names = {v.name for v in variables}
    return sorted((alias, next(iter(targets))) for alias, targets in found.items()
                  if len(targets) == 1 and alias not in names)


def _linkage_names(scan: ScanResult) -> list[str]:
    names = [raw.linkage for raw in scan.variables if raw.linkage]
    names += [d[3] for d in scan.declarations.values() if len(d) > 3 and d[3]]
    names += scan.function_linkage.values()
    return names


def _function_name(
    scan: ScanResult, offset: int, lookup_die: NameLookup, demangled: dict[str, str] | None = None
) -> str:
    """A function as its statics are prefixed: C's ``name``; C++'s demangled ``ns::f(int)``.

    The signature tells overloads apart; without a mangled name (C, ``extern "C"``) the
    DWARF name with its namespaces is used.
    """
    first: str | None = None
    for _ in range(8):  # specification chains are short; a loop in bad input must not hang
        linkage = scan.function_linkage.get(offset)
        if linkage and demangled and linkage in demangled:
            return demangled[linkage]
        name = scan.function_names.get(offset)
        if name and first is None:
            scope = scan.function_scopes.get(offset)
            first = f"{scope}::{name}" if scope else name
        link = scan.function_links.get(offset)
        if link is None:
            if first is None:
                first = lookup_die(offset)[0]
            return first or f"<function@0x{offset:x}>"
        offset = link
    return first or f"<function@0x{offset:x}>"


def _dropped(
    address: int,
    tombstones: set[int],
    starts: list[int],
    allocated: list[Section],
    names_at: dict[int, list[str]] | None,
    names: tuple[str, str | None],
) -> bool:
    """Whether a DW_OP_addr is what a linker leaves for a dropped object, not where one lives.

    Storage comes from DWARF: any other address is real, inside a section or not (a
    memory-mapped register described in DWARF has no symbol and often no section). Only a
    tombstone address with no symbol of the variable there is a dropped object; without a
    symbol table, a tombstone inside a section (0 is flash on a Cortex-M) is given the benefit
    of the doubt.
    """
    if address not in tombstones:
        return False
    if names_at is None:
        return not _inside(address, starts, allocated)
    return not any(name and _named_at(names_at, address, name) for name in names)


def discard_unplaced(
    variables: Iterable[Variable],
    placed: Callable[[int], bool],
    symbol_at: Callable[[int], bool],
) -> list[Variable]:
    """Call discarded the variables whose DWARF address is nowhere memory is known to be.

    ``placed(address)`` says whether an address lies in a loadable segment or section of the
    ELF or in a memory region of the map file; ``symbol_at`` whether the symbol table has a
    symbol there (asked only for the unplaced few, so a warm load of a normal build never reads
    the symbol table). An unplaced address with no symbol is a stale one (a dropped object); a
    memory-mapped register outside the image is real as long as the map's MEMORY names it.
    Returns the variables it changed.
    """
    changed = []
    for var in variables:
        if var.storage != "static" or var.address is None:
            continue
        if placed(var.address) or symbol_at(var.address):
            continue
        var.storage, var.address = "discarded", None
        var.section = var.region = var.input_object = None
        var.read_only = False
        changed.append(var)
    return changed


def _named_at(names_at: dict[int, list[str]], address: int, name: str) -> bool:
    # Function statics and LTO copies get suffixed local symbols: "count.0", "x.lto_priv.0".
    prefix = name + "."
    return any(s == name or s.startswith(prefix) for s in names_at.get(address, ()))


def _inside(address: int, starts: list[int], allocated: list[Section]) -> bool:
    return _section_of(address, starts, allocated) is not None


def _section_of(address: int, starts: list[int], allocated: list[Section]) -> Section | None:
    from bisect import bisect_right

    index = bisect_right(starts, address) - 1
    # Overlapping sections (TLS templates) are rare; look back a few to be safe.
    for i in range(index, max(index - 4, -1), -1):
        if allocated[i].contains(address):
            return allocated[i]
    return None


def _make_unique(variables: list[Variable]) -> None:
    """Prefix colliding names with their file, then with the full unit path, then the DIE.

    In the first round a name shared by exactly one global and any number of file statics
    stays the global's: that is what the name means in C everywhere but inside those files.
    """
    bases = {id(var): var.name for var in variables}
    for round_number, qualifier in enumerate((
        lambda v: os.path.basename(v.unit),
        lambda v: v.unit,
        lambda v: f"{v.unit}#0x{v.die_offset:x}",
    )):
        groups: dict[str, list[Variable]] = {}
        for var in variables:
            groups.setdefault(var.name, []).append(var)
        clashes = [group for group in groups.values() if len(group) > 1]
        if not clashes:
            return
        for group in clashes:
            globals_ = [v for v in group if _is_global(v)]
            keeper = globals_[0] if round_number == 0 and len(globals_) == 1 else None
            for var in group:
                if var is not keeper:
                    var.name = f"{qualifier(var)}::{bases[id(var)]}"


def _is_global(var: Variable) -> bool:
    return var.external and var.function is None


def unique_aliases(variables: list[Variable], by_name: dict[str, Variable]) -> dict[str, Variable]:
    """Shorter names that one variable alone has: the unqualified C++ name (``var`` for
    ``ns::inner::var``) and a function static without the signature (``f::var``)."""
    found: dict[str, list[Variable]] = {}
    for var in variables:
        names = {var.c_name}
        if var.function and "(" in var.function:
            names.add(f"{var.function[: var.function.index('(')]}::{var.c_name}")
        for alias in names - {var.name}:
            found.setdefault(alias, []).append(var)
    return {alias: group[0] for alias, group in found.items()
            if len(group) == 1 and alias not in by_name}
