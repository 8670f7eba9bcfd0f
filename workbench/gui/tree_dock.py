"""The variable tree panel: search box, live refresh, the lazy tree and its messages.

Clicking or expanding a row reads it (and its visible leaves) on the link worker; with *live*
on, the rows in view are read at the chosen rate, one read-many per tick and never
two at once. Edits go through ``VariablePanel.write``: the text is parsed at once (an invalid
entry is refused with a message before anything is sent), then written, then read back.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import QModelIndex, QTimer, Signal
from PySide6.QtWidgets import (
    QAbstractItemView,
    QCheckBox,
    QDoubleSpinBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QTreeView,
    QVBoxLayout,
    QWidget,
)

from workbench.acquire.session import Session
from workbench.introspect.leaf_values import format_leaf, read_length
from workbench.introspect.program import IntrospectError, Program
from workbench.introspect.values import ValueInputError, decode_string

from .link_bridge import LinkBridge
from .tree_model import ADDRESS, VALUE, TreeItem, VariableTreeModel
from .value_delegate import ValueDelegate

FILTER_DELAY_MS = 150
MAX_LIVE_ROWS = 400


def parse_for_write(session: Session, program: Program, path: str, text: str) -> None:
    """Refuse ``text`` for ``path`` at once if the codec cannot parse it (``ValueInputError``)."""
    node = program.resolve(path)
    if node.type.strip().kind == "array":
        return  # strings are checked by the write itself (length against the array)
    session.codec.parse(node.type, text, node.bit_size)


class VariablePanel(QWidget):
    message = Signal(str)  # for the status bar
    valueWritten = Signal(str, object)  # path, value read back

    def __init__(self, bridge: LinkBridge, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.bridge = bridge
        self.connection = bridge.connection
        self.model = VariableTreeModel(self)
        self._live_busy = False
        self._read_again = False  # rows were asked for while a read was out
        self.live_reads = 0  # completed live refreshes, for tests

        self.search = QLineEdit()
        self.search.setPlaceholderText("search, e.g. kp or walk_state.foot")
        self.search.setToolTip("matches names at any depth (members and elements too); a path "
                               "with . or [ matches whole paths; * and ? are wildcards")
        self.search.setClearButtonEnabled(True)
        self.found = QLabel()
        self.found.setStyleSheet("color: #666")
        self.found.setVisible(False)
        self.live_box = QCheckBox("live")
        self.live_box.setToolTip("refresh the visible rows periodically")
        self.rate_box = QDoubleSpinBox()
        self.rate_box.setRange(0.5, 50.0)
        self.rate_box.setValue(5.0)
        self.rate_box.setSuffix(" Hz")
        self.status = QLabel()
        self.status.setWordWrap(True)
        self.status.setStyleSheet("color: #b00020")

        self.view = QTreeView()
        self.view.setModel(self.model)
        self.view.setUniformRowHeights(True)
        self.view.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.view.setDragEnabled(True)
        self.view.setDragDropMode(QAbstractItemView.DragDropMode.DragOnly)
        self.view.setEditTriggers(QAbstractItemView.EditTrigger.DoubleClicked
                                  | QAbstractItemView.EditTrigger.EditKeyPressed
                                  | QAbstractItemView.EditTrigger.SelectedClicked)
        self.view.setItemDelegateForColumn(VALUE, ValueDelegate(self._node_for, self.view))
        header = self.view.header()
        header.setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        header.resizeSection(0, 160)
        header.resizeSection(1, 95)
        header.resizeSection(2, 95)

        bar = QHBoxLayout()
        bar.addWidget(self.search, 1)
        bar.addWidget(self.found)
        bar.addWidget(self.live_box)
        bar.addWidget(self.rate_box)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(bar)
        layout.addWidget(self.view)
        layout.addWidget(self.status)

        self._filter_timer = QTimer(self)
        self._filter_timer.setSingleShot(True)
        self._filter_timer.setInterval(FILTER_DELAY_MS)
        self._filter_timer.timeout.connect(lambda: self.model.set_filter(self.search.text()))
        self.search.textChanged.connect(lambda _: self._filter_timer.start())
        self.live_timer = QTimer(self)
        self.live_timer.timeout.connect(self.refresh_visible)
        # Rows that scroll into view (or appear after a search) are read once, shortly after.
        self._visible_timer = QTimer(self)
        self._visible_timer.setSingleShot(True)
        self._visible_timer.setInterval(FILTER_DELAY_MS)
        self._visible_timer.timeout.connect(self.refresh_visible)
        self.view.verticalScrollBar().valueChanged.connect(lambda _: self._visible_timer.start())
        self.model.modelReset.connect(self._visible_timer.start)
        self.live_box.toggled.connect(self._live_toggled)
        self.rate_box.valueChanged.connect(self._rate_changed)
        self.view.clicked.connect(self._clicked)
        self.view.expanded.connect(self._expanded)
        self.view.collapsed.connect(self.model.forget_pointee)
        self.model.followRequested.connect(self._follow)
        self.model.searchProgress.connect(self._show_found)
        self.model.modelReset.connect(lambda: self.found.setVisible(False))
        self.model.editRequested.connect(self.write)

    def _show_found(self, rows: int, going_on: bool) -> None:
        more = "+" if going_on else ""
        self.found.setText(f"{rows}{more} found" if rows or not going_on else "searching…")
        self.found.setToolTip("scroll down for more" if going_on and rows else "")
        self.found.setVisible(True)
        self._visible_timer.start()  # read the values of the rows the search brought

    # ----- program and session -----
    def set_program(self, program: Program | None) -> None:
        if program is not self.model.program:
            self.model.set_program(program)
            if self.search.text():
                self.model.set_filter(self.search.text())

    def set_session(self, session: Session | None) -> None:
        self.model.set_session(session)
        self._fit_address_column(session)
        self._visible_timer.start()

    def _fit_address_column(self, session: Session | None) -> None:
        """Make the address column as wide as the target's addresses (a host build's run-time
        addresses have twelve hex digits, an MCU's eight), measured once, not per row."""
        program = self.model.program
        if program is None:
            return
        bias = session.bias if session is not None else 0
        highest = max((s.address + s.size for s in program.sections), default=0) + bias
        sample = "0x" + "f" * max(4, len(f"{highest:x}")) + ".31:1"
        width = self.view.fontMetrics().horizontalAdvance(sample) + 16
        self.view.header().resizeSection(ADDRESS, max(width, self.view.header().sectionSize(
            ADDRESS)))

    def _node_for(self, index: Any) -> Any:
        item = self.model.item(index)
        return item.node if item is not None else None

    # ----- reads -----
    def _clicked(self, index: QModelIndex) -> None:
        item = self.model.item(index)
        if item is not None:
            self.read_items([item])

    def _expanded(self, index: QModelIndex) -> None:
        item = self.model.item(index)
        if item is not None:
            self.read_items(item.children or [])

    def _follow(self, item: TreeItem) -> None:
        """Look up on the target what pointer row ``item`` points to, then show and read it."""
        node = item.node
        if self.model.session is None or node is None:
            self.model.add_pointee(item, None, "not connected: a pointer is followed on the "
                                               "target")
            return

        def finished(pointee: Any, error: BaseException | None) -> None:
            self.model.add_pointee(item, pointee, None if error is None else str(error))
            if error is None:
                self.read_items(item.children or [])

        self.connection.follow(node, finished)

    def read_items(self, items: list[TreeItem], key: str | None = None,
                   done: Any = None) -> None:
        leaves = self.model.leaves_to_read(items)
        if not leaves or self.model.session is None:
            if done:
                done()
            return
        bias = self.model.session.bias
        ranges = [(leaf.node.address + bias, read_length(leaf.node))  # type: ignore[union-attr,operator]
                  for leaf in leaves]

        def finished(result: Any, error: BaseException | None) -> None:
            if error is not None:
                self.model.set_item_error(leaves, f"not read: {error}")
            else:
                self.model.apply_values(leaves, result)
            if done:
                done()

        self.connection.read_ranges(ranges, finished, key)

    def visible_items(self) -> list[TreeItem]:
        """The rows in the view's viewport, top to bottom, at most MAX_LIVE_ROWS."""
        result: list[TreeItem] = []
        index = self.view.indexAt(self.view.viewport().rect().topLeft())
        bottom = self.view.viewport().rect().bottom()
        while index.isValid() and len(result) < MAX_LIVE_ROWS:
            if self.view.visualRect(index).top() > bottom:
                break
            item = self.model.item(index)
            if item is not None:
                result.append(item)
            index = self.view.indexBelow(index)
        return result

    def refresh_visible(self) -> None:
        """Read the rows a user can see (one read-many); while a read is still out, once
        more when it is back (the rows may have changed meanwhile: a search, a scroll)."""
        if self._live_busy:
            self._read_again = True
            return
        self._read_again = False
        items = self.visible_items()
        if not items:
            return
        self._live_busy = True
        self.read_items(items, key="tree-live", done=self._live_done)

    def _live_done(self) -> None:
        self._live_busy = False
        self.live_reads += 1
        if self._read_again:
            self._visible_timer.start()

    def _live_toggled(self, on: bool) -> None:
        if on:
            self._rate_changed(self.rate_box.value())
            self.live_timer.start()
        else:
            self.live_timer.stop()

    def _rate_changed(self, hz: float) -> None:
        self.live_timer.setInterval(int(1000 / hz))

    # ----- writes -----
    def write(self, path: str, text: str) -> None:
        """Parse, write and read back ``text`` into ``path``; refusals show in the panel."""
        session, program = self.model.session, self.model.program
        if session is None or program is None:
            self._refuse(f"{path}: not connected; not written")
            return
        try:
            parse_for_write(session, program, path, text)
        except (ValueInputError, IntrospectError) as exc:
            self._refuse(f"{path}: {exc}; not written")
            return

        def finished(result: Any, error: BaseException | None) -> None:
            if error is not None:
                self._refuse(f"{path}: {error}")
                return
            node = program.resolve(path)
            value = decode_string(result) if isinstance(result, bytes) else result
            shown = format_leaf(session.codec, node, value)
            self.model.set_value_text(path, str(shown))
            self.status.clear()
            self.message.emit(f"{path} = {shown} (written and read back)")
            self.valueWritten.emit(path, result)

        self.connection.write_path(path, text, finished)

    def _refuse(self, text: str) -> None:
        self.status.setText(text)
        self.message.emit(text)
