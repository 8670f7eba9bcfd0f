"""The watch list panel: add by path (with completion) or by drop, refresh, edit, reorder.

The refresh timer asks the model for one read plan per tick and runs it as a single read-many
on the link worker; a tick is skipped while the previous read is still out, so a slow target
slows the refresh instead of queueing requests. Value edits are parsed at once (invalid input
is refused with a message) and written and read back on the worker.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import QStringListModel, Qt, QTimer, Signal
from PySide6.QtWidgets import (
    QAbstractItemView,
    QComboBox,
    QCompleter,
    QDoubleSpinBox,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QPushButton,
    QTableView,
    QVBoxLayout,
    QWidget,
)

from workbench.acquire.session import Session
from workbench.introspect.completion import completions
from workbench.introspect.leaf_values import FORMATS
from workbench.introspect.program import IntrospectError, Program
from workbench.introspect.values import ValueInputError
from workbench.model.watch import WatchList

from .link_bridge import LinkBridge
from .tree_dock import parse_for_write
from .value_delegate import KeepEditorDelegate, ValueDelegate
from .watch_model import FORMAT, VALUE, WatchModel

COMPLETE_DELAY_MS = 120
COMPLETION_LIMIT = 50  # paths offered at most
COMPLETION_TRIES = 8  # more goes of the deep search while it offers fewer than the limit


class FormatDelegate(KeepEditorDelegate):
    def createEditor(self, parent: QWidget, option: Any, index: Any) -> QWidget:
        box = QComboBox(parent)
        box.addItems(list(FORMATS))
        self.commit_on_pick(box)
        return box

    def fill_editor(self, editor: QWidget, index: Any) -> None:
        assert isinstance(editor, QComboBox)
        editor.setCurrentText(str(index.data(Qt.ItemDataRole.EditRole)))

    def setModelData(self, editor: QWidget, model: Any, index: Any) -> None:
        assert isinstance(editor, QComboBox)
        model.setData(index, editor.currentText(), Qt.ItemDataRole.EditRole)


class WatchPanel(QWidget):
    message = Signal(str)

    def __init__(self, bridge: LinkBridge, watch: WatchList | None = None,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.bridge = bridge
        self.connection = bridge.connection
        self.model = WatchModel(watch, self)
        self._busy = False
        self.refreshes = 0  # completed refreshes, for the status line and tests

        self.path_box = QLineEdit()
        self.path_box.setPlaceholderText("add variable by path, e.g. sched_stats.overruns")
        self._names = QStringListModel(self)
        self.program: Program | None = None
        self.completer = completer = QCompleter(self._names, self)
        completer.setCaseSensitivity(Qt.CaseSensitivity.CaseInsensitive)
        completer.setFilterMode(Qt.MatchFlag.MatchContains)
        completer.setMaxVisibleItems(15)
        self.path_box.setCompleter(completer)
        # The list follows what is typed (members after a ".", matches at any depth), made
        # once typing pauses rather than per keystroke.
        self._complete_timer = QTimer(self)
        self._complete_timer.setSingleShot(True)
        self._complete_timer.setInterval(COMPLETE_DELAY_MS)
        self._complete_timer.timeout.connect(self._update_completions)
        self.path_box.textEdited.connect(lambda _text: self._complete_timer.start())
        self._completion_tries = COMPLETION_TRIES
        self._retry_timer = QTimer(self)
        self._retry_timer.setSingleShot(True)
        self._retry_timer.setInterval(0)
        self._retry_timer.timeout.connect(self._more_completions)
        self.path_box.textEdited.connect(lambda _text: self._retry_timer.stop())
        add_button = QPushButton("Add")
        self.rate_box = QDoubleSpinBox()
        self.rate_box.setRange(0.2, 50.0)
        self.rate_box.setValue(5.0)
        self.rate_box.setSuffix(" Hz")
        self.rate_box.setToolTip("refresh rate: one read-many for all watched variables")
        remove_button = QPushButton("Remove")
        up_button = QPushButton("Up")
        down_button = QPushButton("Down")
        reset_button = QPushButton("Reset min/max")
        self.status = QLabel()
        self.status.setWordWrap(True)
        self.status.setStyleSheet("color: #b00020")

        self.view = QTableView()
        self.view.setModel(self.model)
        self.view.setSelectionBehavior(QAbstractItemView.SelectionBehavior.SelectRows)
        self.view.setSelectionMode(QAbstractItemView.SelectionMode.ExtendedSelection)
        self.view.setAcceptDrops(True)
        self.view.setDragDropMode(QAbstractItemView.DragDropMode.DropOnly)
        self.view.setDropIndicatorShown(True)
        self.view.verticalHeader().setVisible(False)
        self.view.verticalHeader().setDefaultSectionSize(22)
        self.view.setItemDelegateForColumn(VALUE, ValueDelegate(self._node_for, self.view))
        self.view.setItemDelegateForColumn(FORMAT, FormatDelegate(self.view))
        header = self.view.horizontalHeader()
        header.setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        header.resizeSection(0, 170)
        header.resizeSection(1, 90)
        for column, width in ((2, 64), (3, 50), (4, 50), (5, 44), (6, 64), (7, 64)):
            header.resizeSection(column, width)
        header.setStretchLastSection(True)

        top = QHBoxLayout()
        top.addWidget(self.path_box, 1)
        top.addWidget(add_button)
        top.addWidget(self.rate_box)
        buttons = QHBoxLayout()
        for button in (remove_button, up_button, down_button, reset_button):
            buttons.addWidget(button)
        buttons.addStretch(1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(top)
        layout.addWidget(self.view)
        layout.addLayout(buttons)
        layout.addWidget(self.status)

        add_button.clicked.connect(self.add_typed)
        self.path_box.returnPressed.connect(self.add_typed)
        remove_button.clicked.connect(self.remove_selected)
        up_button.clicked.connect(lambda: self.move_selected(-1))
        down_button.clicked.connect(lambda: self.move_selected(1))
        reset_button.clicked.connect(self.model.reset_extremes)
        self.model.editRequested.connect(self.write)
        self.model.message.connect(self._show)
        self.rate_box.valueChanged.connect(self.set_rate)

        self.timer = QTimer(self)
        self.timer.timeout.connect(self.refresh)
        self.set_rate(self.rate_box.value())
        self.timer.start()

    def _node_for(self, index: Any) -> Any:
        entry = self.model.entry(index)
        return entry.node if entry is not None else None

    def set_session(self, session: Session | None) -> None:
        self.model.set_session(session)
        self.program = session.program if session is not None else None
        self._names.setStringList([])

    def _update_completions(self) -> None:
        text = self.path_box.text()
        found = completions(self.program, text, COMPLETION_LIMIT) \
            if self.program is not None else []
        self._show_completions(text, found)
        # The deep search stops at its time budget (a busy machine, members read from DWARF
        # for the first time): a few more goes follow, a budget an event-loop turn.
        self._completion_tries = 0 if len(found) < COMPLETION_LIMIT else COMPLETION_TRIES
        if self._completion_tries < COMPLETION_TRIES:
            self._retry_timer.start()

    def _more_completions(self) -> None:
        text = self.path_box.text()
        if self.program is None or self._completion_tries >= COMPLETION_TRIES:
            return
        self._completion_tries += 1
        found = completions(self.program, text, COMPLETION_LIMIT)
        if len(found) > self._names.rowCount():
            self._show_completions(text, found)
        if len(found) < COMPLETION_LIMIT:
            self._retry_timer.start()  # each go gets further: the members read are kept

    def _show_completions(self, text: str, found: list[str]) -> None:
        self._names.setStringList(found)
        if found and self.path_box.hasFocus():
            self.completer.setCompletionPrefix(text)
            self.completer.complete()

    def set_rate(self, hz: float) -> None:
        self.rate_box.setValue(hz)
        self.timer.setInterval(max(20, int(1000 / hz)))

    @property
    def rate(self) -> float:
        return self.rate_box.value()

    # ----- editing the list -----
    def add_typed(self) -> None:
        text = self.path_box.text().strip()
        if not text:
            return
        if self.model.add_paths([text]):
            self.path_box.clear()
            self.status.clear()

    def selected_rows(self) -> list[int]:
        return sorted({index.row() for index in self.view.selectionModel().selectedRows()})

    def remove_selected(self) -> None:
        self.model.remove_rows(self.selected_rows())

    def move_selected(self, delta: int) -> None:
        rows = self.selected_rows()
        if len(rows) != 1:
            return
        new_row = self.model.move_row(rows[0], delta)
        self.view.selectRow(new_row)

    # ----- refresh and writes -----
    def refresh(self) -> None:
        if self._busy:
            return
        plan = self.model.plan()
        if plan is None:
            return
        self._busy = True

        def finished(result: Any, error: BaseException | None) -> None:
            self._busy = False
            if error is not None:
                self.model.mark_error(plan, f"not read: {error}")
                return
            self.model.apply(plan, result)
            self.refreshes += 1

        self.connection.read_ranges(plan.ranges, finished, key="watch-refresh")

    def write(self, path: str, text: str) -> None:
        session = self.model.session
        if session is None:
            self._show(f"{path}: not connected; not written")
            return
        try:
            parse_for_write(session, session.program, path, text)
        except (ValueInputError, IntrospectError) as exc:
            self._show(f"{path}: {exc}; not written")
            return

        def finished(result: Any, error: BaseException | None) -> None:
            if error is not None:
                self._show(f"{path}: {error}")
                return
            self.status.clear()
            self.message.emit(f"{path} written and read back")
            self.refresh()

        self.connection.write_path(path, text, finished)

    def _show(self, text: str) -> None:
        self.status.setText(text)
        self.message.emit(text)
