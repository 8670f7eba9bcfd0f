"""Fast scan of ``.debug_info`` for every variable with static storage, without a full DIE walk.

pyelftools builds a Python object per DIE, which costs tens of seconds on a large library; this
module reads the raw bytes itself instead (``dwarf_forms``, ``dwarf_units``). It parses each
unit's abbreviation table once, turns
every abbreviation into a compact plan (runs of fixed-size forms are merged into one byte count),
and then visits only the DIEs that can hold a static variable: the unit's top level, the direct
children of functions and the lexical blocks inside them, and in C++ units namespaces and class
bodies (static members, member functions), with the qualified scope and linkage name of each.
Every other subtree is jumped over with ``DW_AT_sibling`` when the producer emitted it, reading
only that attribute (each abbreviation gets a plan that merges the attributes not wanted into
skips). The result is a flat list of ``RawVariable``
records plus the function names they need; types are left as DIE offsets for ``types.py`` to
resolve lazily. Malformed input raises ``DwarfFormatError``; the scan never loops, because every
step consumes at least one byte or leaves the unit.
"""


from __future__ import annotations

import struct
from dataclasses import dataclass, field
from typing import NamedTuple

from .dwarf_forms import (
    AGGREGATE_KINDS,
    AT_ABSTRACT_ORIGIN,
    AT_CONST_VALUE,
    AT_DECLARATION,
    AT_EXTERNAL,
    AT_IMPORT,
    AT_LANGUAGE,
    AT_LINKAGE_NAME,
    AT_LOCATION,
    AT_MIPS_LINKAGE_NAME,
    AT_NAME,
    AT_SIBLING,
    AT_SPECIFICATION,
    AT_TYPE,
    CPP_LANGUAGES,
    TAG_COMPILE_UNIT,
    TAG_ENUMERATION,
    TAG_IMPORTED_DECLARATION,
    TAG_IMPORTED_MODULE,
    TAG_LEXICAL_BLOCK,
    TAG_MEMBER,
    TAG_NAMESPACE,
    TAG_PARTIAL_UNIT,
    TAG_SUBPROGRAM,
    TAG_VARIABLE,
    Abbrev,
    DebugSections,
    DwarfFormatError,
    _uleb,
)
from .dwarf_units import (
    _SIBLING_ONLY,
    _needs_slow_skip,
    _read_attrs,
    _read_attrs_unit_die,
    _skip,
    _Unit,
    _units,
)

OP_ADDR = 0x03
OP_ADDRX = 0xA1
OP_GNU_ADDR_INDEX = 0xFB
OP_CONSTX = 0xA2
OP_GNU_CONST_INDEX = 0xFC
OP_FORM_TLS_ADDRESS = 0x9B
OP_GNU_PUSH_TLS_ADDRESS = 0xE0


class RawVariable(NamedTuple):
    """One variable DIE as found by the scan; names and types are resolved later."""

    die_offset: int
    unit_index: int
    name: str | None
    type_offset: int | None  # absolute .debug_info offset, None if absent or unreadable
    address: int | None  # static address from DW_OP_addr / DW_OP_addrx, None if none
    storage: str  # "static", "none" (no location), "tls", "const" (DW_AT_const_value), "other"
    external: bool
    declaration: bool
    spec_offset: int | None  # DW_AT_specification or DW_AT_abstract_origin target
    function: str | None  # name of the enclosing function, for function-scope statics
    function_offset: int | None  # DIE offset of that function (to resolve an unnamed one)
    linkage: str | None = None  # DW_AT_linkage_name (the mangled symbol name), if any
    scope: str = ""  # enclosing namespaces and classes as DWARF nests them, "ns::Class"


@dataclass
class UnitInfo:
    offset: int
    version: int
    address_size: int
    name: str


@dataclass
class ScanResult:
    variables: list[RawVariable] = field(default_factory=list)
    units: list[UnitInfo] = field(default_factory=list)
    # Names of functions and declarations by DIE offset, to resolve specification/origin links.
    function_names: dict[int, str] = field(default_factory=dict)
    function_links: dict[int, int] = field(default_factory=dict)
    # Mangled names and DWARF scopes of functions (C++: to name the statics of overloads).
    function_linkage: dict[int, str] = field(default_factory=dict)
    function_scopes: dict[int, str] = field(default_factory=dict)
    # Declarations by DIE offset: (name, type, external[, linkage name, scope]).
    declarations: dict[int, tuple] = field(default_factory=dict)
    # C++ namespaces by DIE offset (qualified name), and the using-declarations, using-directives
    # and namespace aliases that import them: (scope, name or None, target DIE, is a directive).
    namespaces: dict[int, str] = field(default_factory=dict)
    imports: list[tuple[str, str | None, int, bool]] = field(default_factory=list)




def _static_location(unit: _Unit, expr: bytes) -> tuple[str, int | None]:
    """Classify a location expression: a plain static address, thread-local, or anything else."""
    if not expr:
        return "none", None
    op = expr[0]
    if op == OP_ADDR:
        end = 1 + unit.address_size
        if len(expr) < end:
            raise DwarfFormatError("truncated DW_OP_addr")
        address = int.from_bytes(expr[1:end], unit.byteorder)
    elif op in (OP_ADDRX, OP_GNU_ADDR_INDEX, OP_CONSTX, OP_GNU_CONST_INDEX):
        index, end = _uleb(expr, 1)
        address = unit.addrx(index)
    else:
        return "other", None
    rest = expr[end:]
    if not rest:
        return ("static", address) if op not in (OP_CONSTX, OP_GNU_CONST_INDEX) else ("other", None)
    if rest[0] in (OP_FORM_TLS_ADDRESS, OP_GNU_PUSH_TLS_ADDRESS):
        return "tls", None
    return "other", None


_SKIP = 0
_TOP = 1  # unit level and namespaces: variables, functions, (C++) classes
_FUNC = 2
_CLASS = 3  # a C++ class body: static member declarations, member function declarations


def scan(sections: DebugSections) -> ScanResult:
    """Scan every compile unit of ``sections.info``; raise ``DwarfFormatError`` if malformed."""
    try:
        return _scan(sections)
    except DwarfFormatError:
        raise
    except (IndexError, struct.error, KeyError, ValueError, OverflowError) as exc:
        # ValueError: bytes.index finding no NUL terminator before the end of a section.
        raise DwarfFormatError(f"malformed DWARF: {type(exc).__name__}: {exc}") from None


def _scan(sections: DebugSections) -> ScanResult:
    result = ScanResult()
    for unit, pos, unit_end, abbrevs in _units(sections):
        _scan_unit(unit, sections.info, pos, unit_end, abbrevs, result)
    return result



def _scan_unit(
    unit: _Unit,
    data: bytes,
    pos: int,
    end: int,
    abbrevs: dict[int, Abbrev],
    result: ScanResult,
) -> None:
    unit_index = len(result.units)
    unit_name = "?"
    cpp = False
    modes: list[int] = []
    scopes: list[str] = []  # the qualified scope of each level of ``modes``
    functions: list[tuple[str | None, int | None]] = []
    variables = result.variables
    slow = {code: _needs_slow_skip(a) for code, a in abbrevs.items()}
    while pos < end:
        code = data[pos]
        if code < 0x80:
            die_offset = pos
            pos += 1
        else:
            die_offset = pos
            code, pos = _uleb(data, pos)
        if code == 0:
            if not modes:
                break
            scopes.pop()
            if modes.pop() == _FUNC:
                functions.pop()
            if not modes:
                break
            continue
        abbrev = abbrevs.get(code)
        if abbrev is None:
            raise DwarfFormatError(f"unknown abbreviation {code} at 0x{die_offset:x}")
        mode = modes[-1] if modes else -1
        tag = abbrev.tag
        if cpp and abbrev.has_children and (
            (tag == TAG_NAMESPACE and mode == _TOP)
            or (tag in AGGREGATE_KINDS and tag != TAG_ENUMERATION and mode in (_TOP, _CLASS))
        ):
            attrs, pos = _read_attrs(unit, data, pos, abbrev)
            name = attrs.get(AT_NAME)
            if not isinstance(name, str):
                name = "(anonymous namespace)" if tag == TAG_NAMESPACE else None
            if name is None or attrs.get(AT_DECLARATION):
                modes.append(_SKIP)  # an anonymous class has no statics to name
            else:
                modes.append(_TOP if tag == TAG_NAMESPACE else _CLASS)
            scope = scopes[-1]
            scopes.append(f"{scope}::{name}" if scope else str(name))
            if tag == TAG_NAMESPACE:
                result.namespaces[die_offset] = scopes[-1]
            continue
        if cpp and mode == _TOP and tag in (TAG_IMPORTED_DECLARATION, TAG_IMPORTED_MODULE):
            attrs, pos = _read_attrs(unit, data, pos, abbrev)
            target = attrs.get(AT_IMPORT)
            name = attrs.get(AT_NAME)
            if isinstance(target, int):
                result.imports.append((scopes[-1], name if isinstance(name, str) else None,
                                       target, tag == TAG_IMPORTED_MODULE))
            if abbrev.has_children:
                modes.append(_SKIP)
                scopes.append("")
            continue
        if mode == _CLASS and tag in (TAG_VARIABLE, TAG_MEMBER, TAG_SUBPROGRAM):
            attrs, pos = _read_attrs(unit, data, pos, abbrev)
            name = attrs.get(AT_NAME)
            linkage = attrs.get(AT_LINKAGE_NAME, attrs.get(AT_MIPS_LINKAGE_NAME))
            linkage = linkage if isinstance(linkage, str) else None
            if tag == TAG_SUBPROGRAM:
                if isinstance(name, str):
                    result.function_names[die_offset] = name
                if linkage:
                    result.function_linkage[die_offset] = linkage
                result.function_scopes[die_offset] = scopes[-1]
            elif tag == TAG_VARIABLE or attrs.get(AT_DECLARATION):
                type_offset = attrs.get(AT_TYPE)
                result.declarations[die_offset] = (
                    name if isinstance(name, str) else None,
                    type_offset if isinstance(type_offset, int) else None,
                    True, linkage, scopes[-1],
                )
            if abbrev.has_children:
                modes.append(_SKIP)
                scopes.append("")
            continue
        if mode == _SKIP or (mode in (_TOP, _CLASS) and tag not in (
            TAG_VARIABLE, TAG_SUBPROGRAM)) or (
            mode == _FUNC and tag not in (TAG_VARIABLE, TAG_SUBPROGRAM, TAG_LEXICAL_BLOCK)
        ):
            if abbrev.has_children and abbrev.has_sibling and mode != _SKIP:
                attrs, after = _read_attrs(unit, data, pos, abbrev, _SIBLING_ONLY)
                sibling = attrs.get(AT_SIBLING)
                if isinstance(sibling, int) and after <= sibling <= end:
                    pos = sibling
                    continue
                pos = after
                modes.append(_SKIP)
                scopes.append("")
                continue
            if slow[code]:
                pos = _read_attrs(unit, data, pos, abbrev, _SIBLING_ONLY)[1]
            else:
                pos = _skip(data, pos, abbrev.skip)
            if abbrev.has_children:
                modes.append(_SKIP)
                scopes.append("")
            continue
        if mode == -1:
            # The unit DIE: bases for indexed strings and addresses come first.
            attrs, pos = _read_attrs_unit_die(unit, data, pos, abbrev)
            name = attrs.get(AT_NAME)
            unit_name = name if isinstance(name, str) else "?"
            cpp = attrs.get(AT_LANGUAGE) in CPP_LANGUAGES
            if tag not in (TAG_COMPILE_UNIT, TAG_PARTIAL_UNIT) or not abbrev.has_children:
                break
            modes.append(_TOP)
            scopes.append("")
            continue
        if tag == TAG_LEXICAL_BLOCK:
            pos = _read_attrs(unit, data, pos, abbrev, _SIBLING_ONLY)[1] if slow[code] else _skip(
                data, pos, abbrev.skip
            )
            if abbrev.has_children:
                modes.append(_FUNC)
                scopes.append(scopes[-1])
                functions.append(functions[-1])
            continue
        attrs, pos = _read_attrs(unit, data, pos, abbrev)
        linkage = attrs.get(AT_LINKAGE_NAME, attrs.get(AT_MIPS_LINKAGE_NAME))
        linkage = linkage if isinstance(linkage, str) else None
        if tag == TAG_SUBPROGRAM:
            name = attrs.get(AT_NAME)
            link = attrs.get(AT_SPECIFICATION, attrs.get(AT_ABSTRACT_ORIGIN))
            if isinstance(name, str):
                result.function_names[die_offset] = name
            if isinstance(link, int):
                result.function_links[die_offset] = link
            if linkage:
                result.function_linkage[die_offset] = linkage
            if scopes[-1]:
                result.function_scopes[die_offset] = scopes[-1]
            if abbrev.has_children:
                modes.append(_FUNC)
                scopes.append(scopes[-1])
                functions.append((name if isinstance(name, str) else None, die_offset))
            continue
        # A variable.
        if abbrev.has_children:
            modes.append(_SKIP)
            scopes.append("")
        name = attrs.get(AT_NAME)
        name = name if isinstance(name, str) else None
        type_offset = attrs.get(AT_TYPE)
        type_offset = type_offset if isinstance(type_offset, int) else None
        location = attrs.get(AT_LOCATION)
        declaration = bool(attrs.get(AT_DECLARATION, False))
        external = bool(attrs.get(AT_EXTERNAL, False))
        link = attrs.get(AT_SPECIFICATION, attrs.get(AT_ABSTRACT_ORIGIN))
        link = link if isinstance(link, int) else None
        if isinstance(location, bytes):
            storage, address = _static_location(unit, location)
        elif location is None:
            storage, address = ("const" if AT_CONST_VALUE in attrs else "none"), None
        else:
            storage, address = "other", None  # a location list: a local, not static storage
        if mode == _FUNC:
            if storage != "static":
                continue  # locals, parameters and optimised-out locals have no static storage
            function, function_offset = functions[-1]
        else:
            function, function_offset = None, None
            if declaration and link is None:
                result.declarations[die_offset] = (name, type_offset, external, linkage,
                                                   scopes[-1])
        variables.append(
            RawVariable(
                die_offset,
                unit_index,
                name,
                type_offset,
                address,
                storage,
                external,
                declaration,
                link,
                function,
                function_offset,
                linkage,
                scopes[-1] if mode != _FUNC else "",
            )
        )
    result.units.append(UnitInfo(unit.offset, unit.version, unit.address_size, unit_name))


