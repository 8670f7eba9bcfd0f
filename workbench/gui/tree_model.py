"""The variable tree: a lazy ``QAbstractItemModel`` over the introspection ``Program``.

Top-level rows are the program's variables (optionally filtered by path); a row's children are
created only when the view expands it (``canFetchMore``/``fetchMore``), arrays in pages of
``PAGE`` elements, so an array of thousands of elements or a program of many thousands of
variables opens at once. Types are resolved when a row is first shown. Values are read on the
link worker: ``leaves_to_read`` names the rows to refresh and ``apply_values`` fills them in.
Editing the value column hands the text to ``editRequested``; the window writes it. A search
(``set_filter``) reaches members and elements at any depth (``introspect.search``: ``kp`` finds
``balance_state.pid[0].kp``): its hits become the top-level rows, named by their whole path,
pulled from the lazy search a page at a time and in slices of a few milliseconds, so the
window stays responsive on a program of tens of thousands of variables. A pointer
whose target type is known has one child, the object it points to: expanding it asks the dock
(``followRequested``) to read the pointer on the target, and collapsing it forgets the answer.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from typing import Any

from PySide6.QtCore import (
    QAbstractItemModel,
    QModelIndex,
    QPersistentModelIndex,
    Qt,
    QTimer,
    Signal,
)
from PySide6.QtGui import QBrush, QColor

from workbench.acquire.session import Session
from workbench.introspect.leaf_values import (
    decode_leaf,
    format_leaf,
    is_editable,
    is_leaf,
    is_read_only,
    read_length,
)
from workbench.introspect.program import IntrospectError, Node, Program
from workbench.introspect.search import is_path_pattern, search
from workbench.introspect.symbols import Variable

from .tree_item import TreeItem, is_pointer
from .var_mime import paths_to_mime

_NO_FLAGS = Qt.ItemFlag.NoItemFlags
_ITEM_FLAGS = (
    Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable | Qt.ItemFlag.ItemIsDragEnabled
)
_EDITABLE_FLAGS = _ITEM_FLAGS | Qt.ItemFlag.ItemIsEditable
COLUMNS = ("Name", "Type", "Value", "Address", "Section")
NAME, TYPE, VALUE, ADDRESS, SECTION = range(5)
ROOT_PAGE = 500  # top-level rows made per fetch
PAGE = 256  # array elements created per fetch
SEARCH_SLICE_S = 0.02  # the GUI thread searches this long at a time, then lets events in
SEARCH_MAX_ELEMENTS = 256  # elements searched per array, as ``vars --filter`` does

AnyIndex = QModelIndex | QPersistentModelIndex
_ROOT = QModelIndex()


class VariableTreeModel(QAbstractItemModel):
    editRequested = Signal(str, str)  # path, text
    # A pointer row was expanded: its target must be read to know what it points to. The
    # dock asks the link and answers with ``add_pointee`` (the model never waits on a link).
    followRequested = Signal(object)  # TreeItem
    searchProgress = Signal(int, bool)  # rows a search has found so far, whether it goes on

    def __init__(self, parent: Any = None) -> None:
        super().__init__(parent)
        self.program: Program | None = None
        self.session: Session | None = None
        self._all: list[Variable] = []
        # The variables the filter lets through, and the rows made for them so far: top-level
        # rows are made a page at a time, as array elements are, so that a big ELF's tens of
        # thousands of globals do not all pass through the view's layout at once.
        self._matching: list[Variable] = []
        self._roots: list[TreeItem] = []
        self.filter_text = ""
        # A search's hits not yet pulled (None: no search, or every hit is a row already).
        self._hits: Iterator[Node | None] | None = None
        self._search_timer = QTimer(self)
        self._search_timer.setSingleShot(True)
        self._search_timer.setInterval(0)
        self._search_timer.timeout.connect(self._pull_hits)

    # ----- content -----
    def set_program(self, program: Program | None) -> None:
        self.beginResetModel()
        self.program = program
        self._all = sorted(program.variables, key=lambda v: v.name.lower()) if program else []
        self._roots = self._make_roots()
        self.endResetModel()

    def set_session(self, session: Session | None) -> None:
        self.session = session
        # The address column shows run-time addresses while a target is attached (a host
        # build is loaded at a bias), so a new session changes every address shown.
        if self._roots:
            self.dataChanged.emit(self.index(0, ADDRESS), self.index(len(self._roots) - 1,
                                                                      ADDRESS))

    def run_time_address(self, node: Node) -> int | None:
        """Where ``node`` lives on the attached target (its ELF address with no target)."""
        if node.address is None:
            return None
        return node.address + (self.session.bias if self.session is not None else 0)

    def set_filter(self, text: str) -> None:
        """Show the variables, members and elements whose path matches ``text`` (see
        ``introspect.search``; empty: every variable)."""
        self.beginResetModel()
        self.filter_text = text.strip()
        self._roots = self._make_roots()
        self.endResetModel()
        if self._hits is not None:
            self._pull_hits()

    def _make_roots(self) -> list[TreeItem]:
        self._hits = None
        self._search_timer.stop()
        if self.program is None:
            self._matching = []
            return []
        if self.filter_text:
            # Variables whose own name matches come first and at once (a scan of names); the
            # members and elements the lazy search finds follow them.
            needle = self.filter_text.lower()
            by_name = not is_path_pattern(self.filter_text)
            self._matching = [v for v in self._all if needle in v.name.lower()] if by_name \
                else []
            hits = search(self.program, self.filter_text, SEARCH_MAX_ELEMENTS,
                          descend_into_matches=False, between_variables=True)
            self._hits = (node for node in hits
                          if node is None or node.path != node.variable.name) if by_name \
                else hits
        else:
            self._matching = self._all
        return self._root_items(0, min(len(self._matching), ROOT_PAGE))

    def _root_items(self, start: int, end: int) -> list[TreeItem]:
        program = self.program
        assert program is not None
        return [TreeItem(program, None, i, variable=self._matching[i]) for i in range(start, end)]

    @property
    def searching(self) -> bool:
        """Whether a search has hits still to be pulled."""
        return self._hits is not None

    def _pull_hits(self, limit: int = ROOT_PAGE) -> None:
        """Add up to ``limit`` of the search's hits as rows, searching for no longer than a
        slice; until the first page is full, go on after the events queued meanwhile."""
        hits, program = self._hits, self.program
        if hits is None or program is None or len(self._roots) < len(self._matching):
            return  # the variables matched by name are shown first, a page at a time
        found: list[Node] = []
        deadline = time.monotonic() + SEARCH_SLICE_S
        while len(found) < limit and time.monotonic() < deadline:
            try:
                node = next(hits)
            except StopIteration:
                self._hits = None
                break
            if node is not None:  # None: between two variables, a chance to stop on time
                found.append(node)
        if found:
            start = len(self._roots)
            self.beginInsertRows(QModelIndex(), start, start + len(found) - 1)
            self._roots.extend(TreeItem(program, None, start + i, node=node, label=node.path)
                               for i, node in enumerate(found))
            self.endInsertRows()
        if self._hits is not None and len(self._roots) < ROOT_PAGE:
            self._search_timer.start()
        self.searchProgress.emit(len(self._roots), self._hits is not None)

    @property
    def matching_count(self) -> int:
        """How many top-level rows there are (fetched or not yet; a search's so far)."""
        return max(len(self._matching), len(self._roots))

    def reveal(self, path: str) -> QModelIndex:
        """The index of ``path``'s row, searching on until it is found or the search ends
        (for a user who asked for that one object: *Show in tree*)."""
        index = self.index_of_path(path)
        while not index.isValid() and self._hits is not None:
            if len(self._roots) < len(self._matching):
                self.fetchMore(QModelIndex())
            else:
                self._pull_hits()
            index = self.index_of_path(path)
        return index

    def fetch_all_roots(self) -> None:
        """Make every top-level row now (for a caller that needs them all, such as a test)."""
        while self.canFetchMore(QModelIndex()):
            self.fetchMore(QModelIndex())

    def item(self, index: AnyIndex) -> TreeItem | None:
        return index.internalPointer() if index.isValid() else None

    def index_of_path(self, path: str) -> QModelIndex:
        """The index of a top-level variable or an already fetched row, or an invalid one."""
        for position, variable in enumerate(self._matching):  # empty while searching
            if variable.name == path:
                while len(self._roots) <= position:
                    self.fetchMore(QModelIndex())
                item = self._roots[position]
                return self.createIndex(item.row, 0, item)
        items = self._roots
        found: TreeItem | None = None
        stack = list(items)
        while stack:
            item = stack.pop()
            node = item._node
            if node is not None and node.path == path:
                found = item
                break
            stack.extend(item.children or [])
        return self.createIndex(found.row, 0, found) if found else QModelIndex()

    # ----- QAbstractItemModel -----
    def index(self, row: int, column: int, parent: AnyIndex = _ROOT) -> QModelIndex:
        siblings = self._children_of(parent)
        if siblings is None or not 0 <= row < len(siblings) or not 0 <= column < len(COLUMNS):
            return QModelIndex()
        return self.createIndex(row, column, siblings[row])

    def parent(self, index: AnyIndex = _ROOT) -> QModelIndex:  # type: ignore[override]
        item = self.item(index)
        if item is None or item.parent is None:
            return QModelIndex()
        return self.createIndex(item.parent.row, 0, item.parent)

    def _children_of(self, parent: AnyIndex) -> list[TreeItem] | None:
        item = self.item(parent)
        return self._roots if item is None else item.children or []

    def rowCount(self, parent: AnyIndex = _ROOT) -> int:
        if parent.isValid() and parent.column() != 0:
            return 0
        siblings = self._children_of(parent)
        return len(siblings) if siblings is not None else 0

    def columnCount(self, parent: AnyIndex = _ROOT) -> int:
        return len(COLUMNS)

    def hasChildren(self, parent: AnyIndex = _ROOT) -> bool:
        item = self.item(parent)
        if item is None:
            return bool(self._matching) or bool(self._roots) or self._hits is not None
        return item.has_children()

    def canFetchMore(self, parent: AnyIndex) -> bool:
        item = self.item(parent)
        if item is None:
            return len(self._roots) < len(self._matching) or self._hits is not None
        if is_pointer(item) and item.following:
            return False
        fetched = len(item.children) if item.children is not None else 0
        return fetched < item.child_count()

    def fetchMore(self, parent: AnyIndex) -> None:
        item = self.item(parent)
        if item is None and self._hits is not None and len(self._roots) >= len(self._matching):
            self._pull_hits()
            return
        if item is None:
            start = len(self._roots)
            end = min(len(self._matching), start + ROOT_PAGE)
            if end > start:
                self.beginInsertRows(QModelIndex(), start, end - 1)
                self._roots.extend(self._root_items(start, end))
                self.endInsertRows()
            return
        if item.node is None:
            return
        if is_pointer(item):
            if not item.following and not item.children:
                item.following = True
                self.followRequested.emit(item)
            return
        if item.children is None:
            item.children = []
        start = len(item.children)
        node = item.node
        stripped = node.type.strip()
        try:
            if stripped.kind == "array":
                end = min(item.child_count(), start + PAGE)
                nodes = [self.program.resolve(f"{node.path}[{i}]")  # type: ignore[union-attr]
                         for i in range(start, end)]
            else:
                nodes = self.program.children(node)[start:]  # type: ignore[union-attr]
        except IntrospectError as exc:
            item.error = str(exc)
            item.total = start
            return
        if not nodes:
            item.total = start
            return
        self.beginInsertRows(parent, start, start + len(nodes) - 1)
        for offset, child in enumerate(nodes):
            label = child.path[len(node.path):].lstrip(".")
            item.children.append(TreeItem(item.program, item, start + offset, node=child,
                                          label=label))
        self.endInsertRows()

    def add_pointee(self, item: TreeItem, pointee: Node | None, error: str | None) -> None:
        """Show what pointer row ``item`` points to (or why it cannot be followed)."""
        item.following = False
        if item.program is not self.program or item.children or not self._attached(item):
            return  # the tree was rebuilt, or the row was answered already
        label = f"*{item.node.path}" if item.node is not None else "*"  # the C expression
        child = TreeItem(item.program, item, 0, node=pointee, label=label)
        if pointee is None:
            child.error = error or "cannot follow"
            child.total = 0
        self.beginInsertRows(self.createIndex(item.row, 0, item), 0, 0)
        item.children = [child]
        self.endInsertRows()

    def forget_pointee(self, index: AnyIndex) -> None:
        """Drop a collapsed pointer's target row: the pointer may point elsewhere next time."""
        item = self.item(index)
        if item is None or not is_pointer(item) or not item.children:
            return
        self.beginRemoveRows(self.createIndex(item.row, 0, item), 0, len(item.children) - 1)
        item.children = None
        self.endRemoveRows()

    def _attached(self, item: TreeItem) -> bool:
        """Whether ``item`` is still a row of this model (not of a tree since replaced)."""
        while item.parent is not None:
            siblings = item.parent.children or []
            if item.row >= len(siblings) or siblings[item.row] is not item:
                return False
            item = item.parent
        return item.row < len(self._roots) and self._roots[item.row] is item

    def headerData(self, section: int, orientation: Qt.Orientation,
                   role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if orientation == Qt.Orientation.Horizontal and role == Qt.ItemDataRole.DisplayRole:
            return COLUMNS[section]
        return None

    def data(self, index: AnyIndex, role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        item = self.item(index)
        if item is None:
            return None
        column = index.column()
        if role in (Qt.ItemDataRole.DisplayRole, Qt.ItemDataRole.EditRole):
            return self._text(item, column, role == Qt.ItemDataRole.EditRole)
        if role == Qt.ItemDataRole.ToolTipRole:
            node = item.node
            if item.error:
                return item.error
            if node is not None:
                where = "read-only" if is_read_only(node) else "writable"
                text = f"{node.path}: {node.type.spell()} ({where})"
                if column == ADDRESS and node.address is not None and self.session is not None \
                        and self.session.bias:
                    text += f"\nrun-time 0x{self.run_time_address(node):x}, " \
                            f"ELF 0x{node.address:x} (load bias 0x{self.session.bias:x})"
                return text
        if role == Qt.ItemDataRole.ForegroundRole and column == VALUE and item.error:
            return QBrush(QColor("#b00020"))
        if role == Qt.ItemDataRole.ForegroundRole and column == VALUE and item.node is not None \
                and is_read_only(item.node):
            return QBrush(QColor("#666666"))
        return None

    def _text(self, item: TreeItem, column: int, editing: bool) -> str:
        node = item.node
        if column == NAME:
            return item.variable.name if item.variable is not None else item.label
        if node is None:
            return item.error or "" if column == VALUE else ""
        if column == TYPE:
            return node.type.spell()
        if column == VALUE:
            if item.error and not editing:
                return item.error
            return item.text
        if column == ADDRESS:
            address = self.run_time_address(node)
            if address is None:
                return ""
            bits = f".{node.bit_offset}:{node.bit_size}" if node.is_bitfield else ""
            return f"0x{address:x}{bits}"
        if column == SECTION:
            return node.variable.section or ""
        return ""

    def flags(self, index: AnyIndex) -> Qt.ItemFlag:
        # Called for every row whenever the view lays itself out (tens of thousands of rows
        # on a big ELF): the flag sets are built once, and a node is looked at only for the
        # value column, the one place editing can happen.
        item = self.item(index)
        if item is None:
            return _NO_FLAGS
        if index.column() == VALUE:
            node = item.node
            if node is not None and is_editable(node):
                return _EDITABLE_FLAGS
        return _ITEM_FLAGS

    def setData(self, index: AnyIndex, value: Any, role: int = Qt.ItemDataRole.EditRole) -> bool:
        item = self.item(index)
        if item is None or role != Qt.ItemDataRole.EditRole or index.column() != VALUE:
            return False
        node = item.node
        if node is None or not is_editable(node):
            return False
        text = ("true" if value else "false") if isinstance(value, bool) else str(value)
        self.editRequested.emit(node.path, text)
        return False  # the value shown changes when the read-back arrives

    def mimeTypes(self) -> list[str]:
        from .var_mime import PATHS_MIME

        return [PATHS_MIME]

    def mimeData(self, indexes: list[QModelIndex]) -> Any:
        paths: list[str] = []
        for index in indexes:
            item = self.item(index)
            if item is not None and item.node is not None and item.node.path not in paths:
                paths.append(item.node.path)
        return paths_to_mime(paths)

    def supportedDragActions(self) -> Qt.DropAction:
        return Qt.DropAction.CopyAction

    # ----- values -----
    def leaves_to_read(self, items: list[TreeItem]) -> list[TreeItem]:
        """The leaf rows among ``items`` and their fetched children that have an address."""
        result: list[TreeItem] = []
        for item in items:
            candidates = [item, *(item.children or [])]
            for candidate in candidates:
                node = candidate.node
                if node is not None and node.address is not None and is_leaf(node) \
                        and read_length(node) and candidate not in result:
                    result.append(candidate)
        return result

    def apply_values(self, items: list[TreeItem], data: list[bytes]) -> None:
        session = self.session
        if session is None:
            return
        for item, raw in zip(items, data, strict=True):
            node = item.node
            if node is None:
                continue
            before = (item.text, item.error)
            try:
                value = decode_leaf(session.codec, node, raw)
                item.text = format_leaf(session.codec, node, value)
                item.error = None
            except (ValueError, IndexError) as exc:
                item.error = f"cannot decode: {exc}"
            if (item.text, item.error) != before:
                # The live refresh reads every row in sight several times a second; most
                # values stand still, and each change signal is a repaint of its row.
                self._changed(item)

    def set_item_error(self, items: list[TreeItem], message: str) -> None:
        for item in items:
            item.error = message
            self._changed(item)

    def set_value_text(self, path: str, text: str) -> None:
        index = self.index_of_path(path)
        item = self.item(index)
        if item is not None:
            item.text = text
            item.error = None
            self._changed(item)

    def _changed(self, item: TreeItem) -> None:
        index = self.createIndex(item.row, VALUE, item)
        self.dataChanged.emit(index, index, [Qt.ItemDataRole.DisplayRole])
