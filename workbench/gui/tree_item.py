"""A row of the variable tree: a variable, or a member, element or pointee of one.

The node is resolved the first time a row needs it (a big ELF's tens of thousands of rows are
made before any of them is shown), and how many children the row will have is decided once,
from its type: a struct's members, an array's elements, one pointee for a followable pointer.
Whether a row has children at all is answered without reading a struct's members.
"""

from __future__ import annotations

from workbench.introspect.leaf_values import is_leaf
from workbench.introspect.program import IntrospectError, Node, Program
from workbench.introspect.symbols import Variable


class TreeItem:
    __slots__ = ("_node", "children", "error", "following", "label", "parent", "program", "row",
                 "text", "total", "variable")

    def __init__(self, program: Program, parent: TreeItem | None, row: int,
                 variable: Variable | None = None, node: Node | None = None,
                 label: str = "") -> None:
        self.program = program
        self.parent = parent
        self.row = row
        self.variable = variable
        self._node = node
        self.label = label
        self.children: list[TreeItem] | None = None  # None: not fetched yet
        self.total = -1  # number of children there will be (-1: not known yet)
        self.text = ""
        self.error: str | None = None
        self.following = False  # a pointer whose target is being looked up on the target

    @property
    def node(self) -> Node | None:
        if self._node is None and self.variable is not None and self.error is None:
            try:
                self._node = self.program.node(self.variable)
            except IntrospectError as exc:
                self.error = str(exc)
        return self._node

    def has_children(self) -> bool:
        """Whether the row gets an expander: a struct whose members are not read yet is
        taken to have some. The view asks this of every row it lays out, and reading a
        struct's members (its DWARF, then a node per member) for each row in sight made the
        first paint of the tree after loading an ELF take a large part of a second."""
        if self.total >= 0:
            return self.total > 0
        node = self.node
        if node is None:
            return False
        stripped = node.type.strip()
        if stripped.kind in ("struct", "union") and (stripped.incomplete
                                                    or stripped.member_list is None):
            return True  # counted when the row is expanded (an empty struct then shows none)
        return self.child_count() > 0

    def child_count(self) -> int:
        if self.total < 0:
            node = self.node
            if node is None:
                self.total = 0
            else:
                stripped = node.type.strip()
                if stripped.kind == "pointer" and self.program.followable(node):
                    self.total = 1  # the object it points to, found on the target
                elif is_leaf(node):
                    self.total = 0
                elif stripped.kind in ("struct", "union"):
                    self.total = len(self.program.children(node))
                elif stripped.kind == "array" and stripped.count:
                    self.total = stripped.count
                else:
                    self.total = 0
        return self.total


def is_pointer(item: TreeItem) -> bool:
    node = item.node
    return node is not None and node.type.strip().kind == "pointer"
