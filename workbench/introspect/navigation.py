"""Stepping from node to node: members, elements, pointers, and lazy expansion of a node.

``Navigation`` is the part of ``Program`` that walks types rather than loads files: ``resolve``
turns a C access path (``g_robot.legs[1].pid[0].kd``, ``p->x``, ``*p``, ``p[3]``) into a
``Node``, calling a ``follow`` callback (a ``Session`` supplies one) for every step through a
pointer; ``pointee`` builds the node a pointer value points to; ``children`` and ``leaves``
expand a node lazily, so a 100,000-element array costs nothing until its elements are listed.
Members are found through anonymous structs and unions as C does and through C++ base classes,
whose members a derived class may hide. Every problem is an ``IntrospectError``.
"""

from __future__ import annotations

import re
from collections.abc import Iterator

from . import access_path
from .node import INDIRECT, Follow, IntrospectError, Node
from .symbols import Section, Variable
from .types import CType, Member, TypeResolver


class Navigation:
    """The node-walking methods of ``Program``; they need its variables, sections and types."""

    sections: list[Section]
    variables: list[Variable]
    address_size: int

    # Supplied by ``Program``.
    @property
    def resolver(self) -> TypeResolver:
        raise NotImplementedError

    def complete(self, ctype: CType) -> CType:
        raise NotImplementedError

    def node(self, var: Variable) -> Node:
        raise NotImplementedError

    def variable_named(self, name: str) -> Variable | None:
        raise NotImplementedError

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
