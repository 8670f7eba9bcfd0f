"""The C type model, built lazily from DWARF type DIEs on first use.

A variable's type is a DIE offset until someone asks for it; ``TypeResolver.get`` then turns the
DIE chain into ``CType`` objects (cached by offset, so shared and self-referential types are built
once and cycles through pointers terminate). Multi-dimensional arrays become nested one-dimension
arrays, so ``a[2][3]`` is reached step by step and a huge array creates no nodes until an element
is asked for. Bitfields keep DWARF 5's ``data_bit_offset`` meaning whatever the DWARF version:
DWARF 2–4's MSB-relative ``DW_AT_bit_offset`` is converted using the target's byte order.
A ``struct foo;`` declaration (``DW_AT_declaration``) stays incomplete until ``complete`` is
asked for it; that then finds the definition of the same name in another unit through an
index built on first need, and fills the declaration's node in place, so every pointer and
typedef that refers to it sees the complete type from then on. A struct's members are read on
first use of ``members`` (a listing needs only names and sizes). C++ units get C++ spellings as
gdb prints them (``ns::Vec3``, ``int &``, ``unsigned short``, ``Mode::Run``), base classes
become members flagged ``is_base``, and static members take no room in the layout.
"""

from __future__ import annotations

import re
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from .dwarf_dies import DieReader
    from .dwarf_type_index import TypeDefinitions

# DW_ATE_* encodings.
ATE_ADDRESS = 0x01
ATE_BOOLEAN = 0x02
ATE_FLOAT = 0x04
ATE_SIGNED = 0x05
ATE_SIGNED_CHAR = 0x06
ATE_UNSIGNED = 0x07
ATE_UNSIGNED_CHAR = 0x08
ATE_UTF = 0x10

SIGNED_ENCODINGS = frozenset({ATE_SIGNED, ATE_SIGNED_CHAR})


@dataclass(eq=False)
class CType:
    """One node of a type tree; ``kind`` decides which of the other fields mean something."""

    kind: str  # base, enum, typedef, qual, pointer, struct, union, array, function, void
    name: str = ""  # the tag or typedef name as written; "" when anonymous
    size: int | None = None
    encoding: int = 0  # base types: DW_ATE_*
    target: CType | None = None  # typedef, qual, pointer, array element, function return
    qualifiers: tuple[str, ...] = ()  # qual: "const", "volatile", ...
    count: int | None = None  # array: element count, None when unbounded
    member_list: list[Member] | None = None  # see ``members``
    enumerators: dict[int, str] = field(default_factory=dict)
    signed: bool = False  # enums: whether the underlying type is signed
    params: list[CType] = field(default_factory=list)  # function parameter types
    variadic: bool = False
    incomplete: bool = False  # a declaration without its definition
    reference: str = ""  # pointer: "&" or "&&" for a C++ reference (read like a pointer)
    cpp: bool = False  # named in C++ style: ``ns::Vec3``, not ``struct Vec3``
    dwarf_name: str = ""  # C++: the unqualified DW_AT_name behind ``name``
    # Builds the members on first use: listing variables needs a struct's name and size only,
    # and its member DIEs are most of the DWARF.
    member_loader: Callable[[], list[Member]] | None = field(default=None, repr=False)

    @property
    def members(self) -> list[Member]:
        if self.member_list is None:
            # The loader stays set until the list is there: another thread asking meanwhile
            # loads the same list rather than seeing a struct without members.
            loader = self.member_loader
            members = [] if loader is None else loader()
            self.member_list, self.member_loader = members, None
        return self.member_list

    @members.setter
    def members(self, value: list[Member]) -> None:
        self.member_list = value
        self.member_loader = None

    def strip(self) -> CType:
        """This type without typedefs and qualifiers (what decides its layout and kind)."""
        current = self
        seen = 0
        while current.kind in ("typedef", "qual") and current.target is not None and seen < 64:
            current = current.target
            seen += 1
        if current.kind in ("typedef", "qual"):
            return CType("void")
        return current

    @property
    def byte_size(self) -> int | None:
        if self.size is not None:
            return self.size
        stripped = self.strip()
        if stripped is not self:
            return stripped.byte_size
        if self.kind == "array" and self.count is not None and self.target is not None:
            element = self.target.byte_size
            return None if element is None else element * self.count
        return None

    @property
    def is_read_only(self) -> bool:
        """Whether the type itself is const-qualified (at any typedef depth above the object)."""
        current: CType | None = self
        while current is not None and current.kind in ("typedef", "qual"):
            if "const" in current.qualifiers:
                return True
            current = current.target
        return False

    def spell(self, inner: str = "") -> str:
        """The type as C spells it, e.g. ``int *``, ``char [16]``, ``int (*)(int)``."""
        kind = self.kind
        if kind == "pointer":
            target = self.target or CType("void")
            stripped = target.strip() if target.kind in ("typedef", "qual") else target
            wrapped = (self.reference or "*") + _join_declarator(inner)
            if target.kind in ("array", "function") or (
                stripped is target and target.kind in ("array", "function")
            ):
                wrapped = f"({wrapped})"
            return target.spell(wrapped)
        if kind == "qual":
            target = self.target or CType("void")
            quals = " ".join(self.qualifiers)
            if target.kind == "pointer":
                return target.spell(f"{quals}{_join_declarator(inner)}")
            if target.kind == "array":
                # C has no qualified arrays: the qualifier belongs to the element (gdb agrees).
                spelled = target.spell(inner)
                return spelled if spelled.startswith(quals) else f"{quals} {spelled}"
            return f"{quals} {target.spell(inner)}"
        if kind == "array":
            element = self.target or CType("void")
            bound = "" if self.count is None else str(self.count)
            return element.spell(f"{inner}[{bound}]")
        if kind == "function":
            result = self.target or CType("void")
            params = ", ".join(p.spell() for p in self.params)
            if self.variadic:
                params = f"{params}, ..." if params else "..."
            return result.spell(f"{inner}({params or 'void'})")
        base = _base_name(self)
        return f"{base} {inner}" if inner else base


# g++ names integer types the C way ("short int"); C++ tools (gdb, c++filt) spell them in the
# canonical C++ way, which is what a C++ user reads and types.
_CPP_INTEGER_NAMES = [
    (re.compile(r"\blong long unsigned int\b"), "unsigned long long"),
    (re.compile(r"\blong long int\b"), "long long"),
    (re.compile(r"\blong unsigned int\b"), "unsigned long"),
    (re.compile(r"\bshort unsigned int\b"), "unsigned short"),
    (re.compile(r"\blong int\b"), "long"),
    (re.compile(r"\bshort int\b"), "short"),
]


def cpp_spelling(name: str) -> str:
    for pattern, canonical in _CPP_INTEGER_NAMES:
        name = pattern.sub(canonical, name)
    return name


def _join_declarator(inner: str) -> str:
    if not inner:
        return ""
    if inner[0] in "*([":
        return inner
    return " " + inner


def _base_name(t: CType) -> str:
    if t.cpp and t.name:
        return t.name
    if t.kind in ("struct", "union", "enum"):
        return f"{t.kind} {t.name}" if t.name else f"{t.kind} {{...}}"
    if t.kind == "void":
        return "void"
    return t.name or "?"


@dataclass(eq=False)
class Member:
    """A struct or union member; ``name`` is None for an anonymous struct or union member."""

    name: str | None
    offset: int  # bytes from the start of the containing object
    type: CType
    bit_size: int | None = None
    data_bit_offset: int | None = None  # bits from the start of the containing object
    is_base: bool = False  # a C++ base class subobject (``name`` is the base's type name)


_POINTER_TAGS = ("DW_TAG_pointer_type", "DW_TAG_reference_type", "DW_TAG_rvalue_reference_type")
_REFERENCES = {"DW_TAG_reference_type": "&", "DW_TAG_rvalue_reference_type": "&&"}
# DW_LANG_* of C++ (see dwarf_forms.CPP_LANGUAGES) and the DIEs that make a C++ scope.
_CPP_LANGUAGES = frozenset({0x04, 0x19, 0x1A, 0x21, 0x2A, 0x2B})
_SCOPE_TAGS = ("DW_TAG_namespace", "DW_TAG_structure_type", "DW_TAG_class_type",
               "DW_TAG_union_type")
_NAMED_TAGS = ("DW_TAG_structure_type", "DW_TAG_class_type", "DW_TAG_union_type",
               "DW_TAG_enumeration_type", "DW_TAG_typedef")


class TypeResolver:
    """Builds ``CType`` trees from DIEs (``dwarf_dies.DieReader``) on demand, cached by offset."""

    def __init__(
        self,
        dies: DieReader,
        little_endian: bool,
        unit_offsets: list[int],
        definitions: Callable[[], TypeDefinitions] | None = None,
    ) -> None:
        self._dies = dies
        self._little_endian = little_endian
        self._unit_offsets = unit_offsets
        self._cache: dict[int, CType] = {}
        self._definitions_source = definitions
        self._definitions: TypeDefinitions | None = None
        self._cpp_units: dict[int, bool] = {}
        # The GUI thread (tree) and the link thread (plots) resolve at once: neither may see
        # a node the other has half built (registered before its children, for cycles).
        self._lock = threading.RLock()

    def complete(self, ctype: CType) -> str | None:
        """Complete an incomplete struct, union or enum from its definition in another unit.

        Returns None when ``ctype`` is (now) complete, otherwise why it cannot be completed.
        Several definitions of the same name with different sizes are ambiguous (C allows a
        file-local ``struct foo`` per unit), so none of them is taken.
        """
        with self._lock:
            return self._complete(ctype)

    def _complete(self, ctype: CType) -> str | None:
        if not ctype.incomplete:
            return None
        spelled = ctype.spell()
        if not ctype.name or ctype.kind not in ("struct", "union", "enum"):
            return f"{spelled} is incomplete and has no name to look its definition up by"
        if self._definitions_source is None:
            return f"{spelled} is incomplete (no definition index)"
        if self._definitions is None:
            self._definitions = self._definitions_source()
        found = self._definitions.get((ctype.kind, ctype.dwarf_name or ctype.name), [])
        if not found:
            return f"{spelled} is incomplete: no unit of the ELF defines it"
        if len({size for _, size in found}) > 1:
            return f"{spelled} is incomplete and {len(found)} units define it differently"
        definition = self.get(found[0][0])
        if definition.incomplete or definition.kind != ctype.kind:
            return f"{spelled} is incomplete: its definition could not be read"
        ctype.size = definition.size
        ctype.member_list, ctype.member_loader = None, lambda: definition.members
        ctype.enumerators = definition.enumerators
        ctype.signed = definition.signed
        ctype.incomplete = False
        return None

    def die_at(self, offset: int) -> Any:
        with self._lock:
            return self._dies.die_at(offset)

    def get(self, offset: int | None) -> CType:
        if offset is None:
            return CType("void")
        with self._lock:
            cached = self._cache.get(offset)
            if cached is not None:
                return cached
            return self._build(self.die_at(offset))

    def _ref(self, die: Any, attribute: str = "DW_AT_type") -> CType:
        if attribute not in die.attributes:
            return CType("void")
        try:
            target = die.get_DIE_from_attribute(attribute)
        except Exception:  # ref_sig8 without type units, alternate files: unknown, not fatal
            return CType("void", name="<unreadable type>")
        cached = self._cache.get(target.offset)
        return cached if cached is not None else self._build(target)

    def _is_cpp(self, die: Any) -> bool:
        unit = die.cu
        known = self._cpp_units.get(unit.cu_offset)
        if known is None:
            language = _attr_int(unit.get_top_DIE().attributes, "DW_AT_language")
            known = self._cpp_units[unit.cu_offset] = language in _CPP_LANGUAGES
        return known

    def _qualified(self, die: Any, name: str) -> str:
        """``name`` with the namespaces and classes that enclose ``die``, as C++ spells it."""
        parts = [name]
        parent = die.get_parent()
        depth = 0
        while parent is not None and parent.tag in _SCOPE_TAGS and depth < 32:
            scope = _attr_str(parent.attributes, "DW_AT_name")
            if not scope and parent.tag != "DW_TAG_namespace":
                break  # inside an anonymous class: gdb names no scope either
            parts.append(scope or "(anonymous namespace)")
            parent = parent.get_parent()
            depth += 1
        return "::".join(reversed(parts))

    def _build(self, die: Any) -> CType:
        tag = die.tag
        attrs = die.attributes
        name = _attr_str(attrs, "DW_AT_name")
        size = _attr_int(attrs, "DW_AT_byte_size")
        node = CType("void", name=name, size=size)
        # Registered before children are built, so that cycles end at this node.
        self._cache[die.offset] = node
        if tag in _NAMED_TAGS and self._is_cpp(die):
            node.cpp = True
            if name:
                node.dwarf_name = name
                node.name = cpp_spelling(self._qualified(die, name))
        elif tag == "DW_TAG_base_type" and name and self._is_cpp(die):
            node.name = cpp_spelling(name)
        if tag == "DW_TAG_base_type":
            node.kind = "base"
            node.encoding = _attr_int(attrs, "DW_AT_encoding") or 0
        elif tag == "DW_TAG_enumeration_type":
            node.kind = "enum"
            underlying = self._ref(die) if "DW_AT_type" in attrs else None
            values: dict[int, str] = {}
            for child in die.iter_children():
                if child.tag == "DW_TAG_enumerator":
                    value = child.attributes["DW_AT_const_value"]
                    label = _attr_str(child.attributes, "DW_AT_name")
                    # A scoped enumerator is written Mode::Run, as gdb prints it.
                    scoped = _attr_flag(attrs, "DW_AT_enum_class") and node.name
                    values[int(value)] = f"{node.name}::{label}" if scoped else label
            node.enumerators = values
            if underlying is not None and underlying.strip().kind == "base":
                node.signed = underlying.strip().encoding in SIGNED_ENCODINGS
            else:
                node.signed = any(v < 0 for v in values)
            node.incomplete = _attr_flag(attrs, "DW_AT_declaration") and size is None
        elif tag == "DW_TAG_typedef":
            node.kind = "typedef"
            node.target = self._ref(die)
        elif tag in (
            "DW_TAG_const_type",
            "DW_TAG_volatile_type",
            "DW_TAG_restrict_type",
            "DW_TAG_atomic_type",
        ):
            node.kind = "qual"
            node.qualifiers = (tag[7:-5].replace("atomic", "_Atomic"),)
            node.target = self._ref(die)
            node.name = ""
        elif tag in _POINTER_TAGS:
            node.kind = "pointer"
            if node.size is None:
                node.size = die.cu["address_size"]
            node.reference = _REFERENCES.get(tag, "")
            node.target = self._ref(die)
        elif tag in ("DW_TAG_structure_type", "DW_TAG_union_type", "DW_TAG_class_type"):
            node.kind = "union" if tag == "DW_TAG_union_type" else "struct"
            node.incomplete = _attr_flag(attrs, "DW_AT_declaration") and size is None
            node.member_loader = lambda: self._locked_members(die, node)
        elif tag == "DW_TAG_array_type":
            self._build_array(node, die)
        elif tag == "DW_TAG_subroutine_type":
            node.kind = "function"
            node.target = self._ref(die)
            for child in die.iter_children():
                if child.tag == "DW_TAG_formal_parameter":
                    node.params.append(self._ref(child))
                elif child.tag == "DW_TAG_unspecified_parameters":
                    node.variadic = True
            if not node.params and self._is_cpp(die):
                node.variadic = False  # g++ marks C++'s "()" so; it means (void) there
        elif tag == "DW_TAG_unspecified_type":
            node.kind = "void"
        else:
            node.kind = "void"
            node.name = node.name or f"<{tag}>"
        return node

    def _locked_members(self, die: Any, node: CType) -> list[Member]:
        with self._lock:
            return self._members(die, node)

    def _members(self, die: Any, node: CType) -> list[Member]:
        members = []
        for child in die.iter_children():
            # A static member (DW_AT_declaration; DWARF 5 makes it a variable) is stored
            # elsewhere and takes no room in the object.
            if child.tag == "DW_TAG_member" and "DW_AT_declaration" not in child.attributes:
                member = self._member(child, node.size)
            elif child.tag == "DW_TAG_inheritance":
                member = self._member(child, node.size)
                if member is not None:
                    member.is_base = True
                    member.name = member.type.strip().name or None
            else:
                continue
            if member is not None:
                members.append(member)
        return members

    def _build_array(self, node: CType, die: Any) -> None:
        element = self._ref(die)
        counts: list[int | None] = []
        for child in die.iter_children():
            if child.tag not in ("DW_TAG_subrange_type", "DW_TAG_enumeration_type"):
                continue
            a = child.attributes
            count = _attr_int(a, "DW_AT_count")
            if count is None:
                upper = _attr_int(a, "DW_AT_upper_bound")
                if upper is not None:
                    lower = _attr_int(a, "DW_AT_lower_bound") or 0
                    count = upper - lower + 1
            counts.append(count if count is None or count >= 0 else None)
        if not counts:
            counts = [None]
        # Build the innermost dimension first: int a[2][3] is array 2 of (array 3 of int).
        current = element
        for count in reversed(counts[1:]):
            current = CType("array", target=current, count=count)
        node.kind = "array"
        node.name = ""
        node.target = current
        node.count = counts[0]
        node.size = None

    def _member(self, die: Any, container_size: int | None) -> Member | None:
        """One member; None for one at no fixed offset (a virtual base class)."""
        attrs = die.attributes
        name = _attr_str(attrs, "DW_AT_name") or None
        member_type = self._ref(die)
        offset = _member_location(attrs.get("DW_AT_data_member_location"))
        if offset is None:
            return None
        bit_size = _attr_int(attrs, "DW_AT_bit_size")
        data_bit_offset = None
        if bit_size is not None:
            if "DW_AT_data_bit_offset" in attrs:
                data_bit_offset = int(attrs["DW_AT_data_bit_offset"])
            else:
                msb_offset = _attr_int(attrs, "DW_AT_bit_offset") or 0
                storage = _attr_int(attrs, "DW_AT_byte_size") or member_type.byte_size or 0
                if self._little_endian:
                    data_bit_offset = offset * 8 + storage * 8 - msb_offset - bit_size
                else:
                    data_bit_offset = offset * 8 + msb_offset
            offset = data_bit_offset // 8
        return Member(name, offset, member_type, bit_size, data_bit_offset)


def _member_location(attr: Any) -> int | None:
    """``DW_AT_data_member_location``: a constant, or (DWARF 2) a ``DW_OP_plus_uconst`` block.

    Any other expression (a virtual base's offset, read from the vtable at run time) is None.
    """
    if attr is None:
        return 0
    value = attr
    if isinstance(value, int):
        return value
    expr = bytes(value)
    if expr and expr[0] in (0x23, 0x10):  # DW_OP_plus_uconst / DW_OP_constu
        result = 0
        shift = 0
        for byte in expr[1:]:
            result |= (byte & 0x7F) << shift
            shift += 7
            if byte < 0x80:
                break
        return result
    return None


# A DIE's ``attributes`` map DW_AT_* names to plain values (see ``dwarf_dies``).
def _attr_int(attrs: dict[str, Any], name: str) -> int | None:
    value = attrs.get(name)
    if value is None or not isinstance(value, int):
        return None
    return int(value)


def _attr_flag(attrs: dict[str, Any], name: str) -> bool:
    return bool(attrs.get(name))


def _attr_str(attrs: dict[str, Any], name: str) -> str:
    value = attrs.get(name)
    if value is None:
        return ""
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    return str(value)
