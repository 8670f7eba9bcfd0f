"""The watch list as a table model over the Qt-free ``WatchList``.

Columns: variable, value, format, scale, offset, unit, min, max, type. The value column is
edited like the tree (the window writes and reads back); format, scale, offset and unit change
only the display. Rows whose value changed in the last refresh are highlighted. Variables
dropped with the paths MIME type are added; the model never talks to the link itself.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import (
    QAbstractTableModel,
    QMimeData,
    QModelIndex,
    QPersistentModelIndex,
    Qt,
    Signal,
)
from PySide6.QtGui import QBrush, QColor

from workbench.acquire.session import Session
from workbench.introspect.leaf_values import FORMATS, is_editable
from workbench.introspect.program import IntrospectError
from workbench.model.watch import ReadPlan, WatchEntry, WatchList

from .var_mime import PATHS_MIME, paths_from_mime

COLUMNS = ("Variable", "Value", "Format", "Scale", "Offset", "Unit", "Min", "Max", "Type")
NAME, VALUE, FORMAT, SCALE, OFFSET, UNIT, MINIMUM, MAXIMUM, TYPE = range(len(COLUMNS))
CHANGED_BRUSH = QBrush(QColor("#fff3b0"))
ERROR_BRUSH = QBrush(QColor("#b00020"))

AnyIndex = QModelIndex | QPersistentModelIndex
_ROOT = QModelIndex()


def _number_text(value: float | None) -> str:
    return "" if value is None else f"{value:.6g}"


class WatchModel(QAbstractTableModel):
    editRequested = Signal(str, str)  # path, text
    message = Signal(str)

    def __init__(self, watch: WatchList | None = None, parent: Any = None) -> None:
        super().__init__(parent)
        self.watch = watch or WatchList()
        self.session: Session | None = None

    # ----- content -----
    def set_session(self, session: Session | None) -> None:
        self.beginResetModel()
        self.session = session
        self.watch.bind(session.program if session is not None else self.watch.program)
        self.endResetModel()

    def add_paths(self, paths: list[str]) -> list[WatchEntry]:
        try:
            added = self.watch.add_paths(paths)
        except IntrospectError as exc:
            self.message.emit(f"not added: {exc}")
            return []
        if added:
            self.beginResetModel()
            self.endResetModel()
        return added

    def restore(self, items: list[dict[str, Any]]) -> None:
        self.beginResetModel()
        try:
            self.watch.restore(items)
        finally:
            self.endResetModel()

    def remove_rows(self, rows: list[int]) -> None:
        ids = {self.watch.entries[r].id for r in rows if 0 <= r < len(self.watch.entries)}
        self.beginResetModel()
        self.watch.remove(ids)
        self.endResetModel()

    def move_row(self, row: int, delta: int) -> int:
        target = row + delta
        if not (0 <= row < len(self.watch.entries) and 0 <= target < len(self.watch.entries)):
            return row
        self.beginResetModel()
        self.watch.move(row, target)
        self.endResetModel()
        return target

    def reset_extremes(self) -> None:
        self.watch.reset_extremes()
        self._all_changed()

    def entry(self, index: AnyIndex) -> WatchEntry | None:
        if not index.isValid() or not 0 <= index.row() < len(self.watch.entries):
            return None
        return self.watch.entries[index.row()]

    # ----- refresh -----
    def plan(self) -> ReadPlan | None:
        return self.watch.plan(self.session) if self.session is not None else None

    def apply(self, plan: ReadPlan, data: list[bytes]) -> None:
        if self.session is None:
            return
        self.watch.apply(self.session, plan, data)
        self._all_changed()

    def mark_error(self, plan: ReadPlan, message: str) -> None:
        for entry_id in plan.ids:
            entry = self.watch.by_id(entry_id)
            if entry is not None:
                entry.error = message
        self._all_changed()

    def _all_changed(self) -> None:
        if self.watch.entries:
            self.dataChanged.emit(self.index(0, 0), self.index(self.rowCount() - 1,
                                                               len(COLUMNS) - 1))

    # ----- table -----
    def rowCount(self, parent: AnyIndex = _ROOT) -> int:
        return 0 if parent.isValid() else len(self.watch.entries)

    def columnCount(self, parent: AnyIndex = _ROOT) -> int:
        return 0 if parent.isValid() else len(COLUMNS)

    def headerData(self, section: int, orientation: Qt.Orientation,
                   role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        if orientation == Qt.Orientation.Horizontal and role == Qt.ItemDataRole.DisplayRole:
            return COLUMNS[section]
        return None

    def data(self, index: AnyIndex, role: int = Qt.ItemDataRole.DisplayRole) -> Any:
        entry = self.entry(index)
        if entry is None:
            return None
        column = index.column()
        if role in (Qt.ItemDataRole.DisplayRole, Qt.ItemDataRole.EditRole):
            return self._text(entry, column, role == Qt.ItemDataRole.EditRole)
        if role == Qt.ItemDataRole.BackgroundRole and column == VALUE and entry.changed:
            return CHANGED_BRUSH
        if role == Qt.ItemDataRole.ForegroundRole and column == VALUE and entry.error:
            return ERROR_BRUSH
        if role == Qt.ItemDataRole.ToolTipRole:
            return entry.error or entry.path
        return None

    def _text(self, entry: WatchEntry, column: int, editing: bool) -> str:
        if column == NAME:
            return entry.path
        if column == VALUE:
            if entry.error and not editing:
                return entry.error
            if editing and entry.node is not None and self.session is not None \
                    and entry.value is not None:
                # Edit the raw value, not the scaled display.
                return self.session.codec.format(entry.node.type, entry.value) \
                    if not isinstance(entry.value, str) else repr(entry.value)
            return entry.text
        if column == FORMAT:
            return entry.fmt
        if column == SCALE:
            return f"{entry.scale:g}"
        if column == OFFSET:
            return f"{entry.offset:g}"
        if column == UNIT:
            return entry.unit
        if column == MINIMUM:
            return _number_text(entry.minimum)
        if column == MAXIMUM:
            return _number_text(entry.maximum)
        if column == TYPE:
            return entry.node.type.spell() if entry.node is not None else ""
        return ""

    def flags(self, index: AnyIndex) -> Qt.ItemFlag:
        entry = self.entry(index)
        base = Qt.ItemFlag.ItemIsEnabled | Qt.ItemFlag.ItemIsSelectable
        if entry is None:
            return base | Qt.ItemFlag.ItemIsDropEnabled
        column = index.column()
        if column in (FORMAT, SCALE, OFFSET, UNIT):
            base |= Qt.ItemFlag.ItemIsEditable
        if column == VALUE and entry.node is not None and is_editable(entry.node):
            base |= Qt.ItemFlag.ItemIsEditable
        return base | Qt.ItemFlag.ItemIsDropEnabled

    def setData(self, index: AnyIndex, value: Any, role: int = Qt.ItemDataRole.EditRole) -> bool:
        entry = self.entry(index)
        if entry is None or role != Qt.ItemDataRole.EditRole:
            return False
        column = index.column()
        text = str(value).strip()
        if column == VALUE:
            self.editRequested.emit(entry.path, text)
            return False  # shown when the read-back arrives
        if column == FORMAT:
            if text not in FORMATS:
                self.message.emit(f"unknown format {text!r} (one of {', '.join(FORMATS)})")
                return False
            entry.fmt = text
        elif column in (SCALE, OFFSET):
            try:
                number = float(text)
            except ValueError:
                self.message.emit(f"{text!r} is not a number")
                return False
            if column == SCALE:
                entry.scale = number
            else:
                entry.offset = number
            entry.reset_extremes()
        elif column == UNIT:
            entry.unit = text
        else:
            return False
        if self.session is not None:
            self.watch.refresh_text(entry, self.session)
        self.dataChanged.emit(self.index(index.row(), 0),
                              self.index(index.row(), len(COLUMNS) - 1))
        return True

    # ----- drops -----
    def mimeTypes(self) -> list[str]:
        return [PATHS_MIME]

    def supportedDropActions(self) -> Qt.DropAction:
        return Qt.DropAction.CopyAction | Qt.DropAction.MoveAction

    def canDropMimeData(self, data: QMimeData, action: Qt.DropAction, row: int, column: int,
                        parent: AnyIndex) -> bool:
        return data.hasFormat(PATHS_MIME)

    def dropMimeData(self, data: QMimeData, action: Qt.DropAction, row: int, column: int,
                     parent: AnyIndex) -> bool:
        paths = paths_from_mime(data)
        if not paths:
            return False
        return bool(self.add_paths(paths))
