"""What the introspection layer hands out: ``Node``, one object reached by a C access path.

A ``Node`` is a variable or a part of one (a member, an element, a bitfield, a C++ base class
subobject, or the object behind a followed pointer) with its ELF address and type; ``Follow``
is the callback that reads a pointer to step through it. ``IntrospectError`` is the one error
the layer raises for an unusable input file or an unknown path, always with a one-line message.
They live apart from ``Program`` so that the navigation and the loading modules share them
without importing each other.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from .symbols import Variable
from .types import CType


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
