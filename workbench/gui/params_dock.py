"""The parameters panel: the firmware's parameter registry as an editable, grouped table.

Rows are grouped by module (the name up to its last dot: ``core.log_level`` is in ``core``)
and show value, type, unit, range, default, flags and description. Editing a value sets it on
the target (out-of-range and read-only refusals come back as messages and the old value is
shown again); the buttons save to or load from the target's storage and to or from a JSON
file of name → value. The filter box keeps the rows whose full name or description contains
its text (case-insensitive), and the groups that still have rows.
"""

from __future__ import annotations

import json
from typing import Any

from PySide6.QtCore import Qt, Signal
from PySide6.QtWidgets import (
    QFileDialog,
    QHBoxLayout,
    QHeaderView,
    QLabel,
    QLineEdit,
    QPushButton,
    QTreeWidget,
    QTreeWidgetItem,
    QVBoxLayout,
    QWidget,
)

from workbench.model.connection import Connection
from workbench.model.records import ParamInfo, ParamType

from .link_bridge import LinkBridge

COLUMNS = ("Parameter", "Value", "Type", "Unit", "Min", "Max", "Default", "Flags", "Description")
VALUE = 1
ID_ROLE = Qt.ItemDataRole.UserRole + 1


def value_text(info_type: ParamType, value: Any) -> str:
    if info_type is ParamType.BOOL:
        return "true" if value else "false"
    if info_type is ParamType.F32:
        return f"{float(value):.6g}"
    return str(value)


def parse_param(info: ParamInfo, text: str) -> bool | int | float:
    """The value typed for a parameter; ``ValueError`` with a clear message if it is wrong."""
    text = text.strip()
    if info.type is ParamType.BOOL:
        lowered = text.lower()
        if lowered in ("true", "1", "on", "yes"):
            return True
        if lowered in ("false", "0", "off", "no"):
            return False
        raise ValueError(f"{info.name}: {text!r} is not a boolean (true/false)")
    if info.type is ParamType.F32:
        try:
            return float(text)
        except ValueError:
            raise ValueError(f"{info.name}: {text!r} is not a number") from None
    try:
        return int(text.replace("_", ""), 0)
    except ValueError:
        raise ValueError(f"{info.name}: {text!r} is not an integer") from None


class ParamsPanel(QWidget):
    message = Signal(str)

    def __init__(self, bridge: LinkBridge, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.bridge = bridge
        self.connection = bridge.connection
        self.infos: dict[int, ParamInfo] = {}
        self._filling = False

        self.table = QTreeWidget()
        self.table.setColumnCount(len(COLUMNS))
        self.table.setHeaderLabels(list(COLUMNS))
        self.table.setUniformRowHeights(True)
        self.table.header().setSectionResizeMode(QHeaderView.ResizeMode.Interactive)
        self.table.header().resizeSection(0, 200)
        self.note = QLabel()
        self.note.setWordWrap(True)
        self.note.setStyleSheet("color: #666; padding: 6px")
        self.note.setVisible(False)
        self.action_buttons: list[QPushButton] = []
        buttons = QHBoxLayout()
        for label, slot in (("Refresh", self.refresh), ("Save to target", self.save_target),
                            ("Load from target", self.load_target),
                            ("Defaults", self.load_defaults),
                            ("Save file…", self._save_file_dialog),
                            ("Load file…", self._load_file_dialog)):
            button = QPushButton(label)
            button.clicked.connect(slot)
            buttons.addWidget(button)
            self.action_buttons.append(button)
        self.filter_box = QLineEdit()
        self.filter_box.setPlaceholderText("filter parameters, e.g. kp")
        self.filter_box.setClearButtonEnabled(True)
        self.filter_box.textChanged.connect(self.apply_filter)
        buttons.addWidget(self.filter_box, 1)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(buttons)
        layout.addWidget(self.note)
        layout.addWidget(self.table)
        self.table.itemChanged.connect(self._edited)

    def refresh(self) -> None:
        self.connection.list_params(self._listed)

    def _listed(self, result: Any, error: BaseException | None) -> None:
        if error is not None:
            self.message.emit(f"parameters not read: {error}")
            return
        self.show_params(result)

    def set_unavailable(self, reason: str) -> None:
        """No parameters on this target: say why instead of a table and buttons that fail."""
        self._filling = True
        try:
            self.table.clear()
            self.infos = {}
        finally:
            self._filling = False
        self.note.setText(reason)
        self.note.setVisible(True)
        for button in self.action_buttons:
            button.setEnabled(False)

    def show_params(self, infos: list[ParamInfo]) -> None:
        self.note.setVisible(False)
        for button in self.action_buttons:
            button.setEnabled(True)
        self._filling = True
        try:
            self.table.clear()
            self.infos = {info.id: info for info in infos}
            groups: dict[str, QTreeWidgetItem] = {}
            for info in infos:
                module = info.name.rsplit(".", 1)[0] if "." in info.name else "(none)"
                group = groups.get(module)
                if group is None:
                    group = QTreeWidgetItem(self.table, [module])
                    group.setFirstColumnSpanned(True)
                    groups[module] = group
                flags = ", ".join(f for f, on in (("read-only", info.read_only),
                                                 ("saved", info.persistent)) if on)
                row = QTreeWidgetItem(group, [
                    info.name.rsplit(".", 1)[-1], value_text(info.type, info.value),
                    info.type.name.lower(), info.unit, value_text(info.type, info.minimum),
                    value_text(info.type, info.maximum), value_text(info.type, info.default),
                    flags, info.description])
                row.setData(0, ID_ROLE, info.id)
                row.setToolTip(0, info.name)
                if not info.read_only:
                    row.setFlags(row.flags() | Qt.ItemFlag.ItemIsEditable)
            self.table.expandAll()
        finally:
            self._filling = False
        self.apply_filter(self.filter_box.text())

    def apply_filter(self, text: str) -> None:
        """Show the rows whose name or description contains ``text``; the rest are hidden."""
        needle = text.strip().lower()
        for g in range(self.table.topLevelItemCount()):
            group = self.table.topLevelItem(g)
            shown = 0
            for r in range(group.childCount()):
                row = group.child(r)
                hay = f"{row.toolTip(0)} {row.text(len(COLUMNS) - 1)}".lower()
                row.setHidden(bool(needle) and needle not in hay)
                shown += not row.isHidden()
            group.setHidden(shown == 0 and bool(needle))

    def row_of(self, name: str) -> QTreeWidgetItem | None:
        for info in self.infos.values():
            if info.name == name:
                for group in range(self.table.topLevelItemCount()):
                    top = self.table.topLevelItem(group)
                    for child in range(top.childCount()):
                        item = top.child(child)
                        if item.data(0, ID_ROLE) == info.id:
                            return item
        return None

    def _edited(self, item: QTreeWidgetItem, column: int) -> None:
        if self._filling or column != VALUE:
            return
        pid = item.data(0, ID_ROLE)
        info = self.infos.get(pid)
        if info is None:
            return
        try:
            value = parse_param(info, item.text(VALUE))
        except ValueError as exc:
            self._restore(item, info, str(exc))
            return
        self.set_value(info, value, item)

    def set_value(self, info: ParamInfo, value: Any, item: QTreeWidgetItem | None = None) -> None:
        def finished(result: Any, error: BaseException | None) -> None:
            row = item or self.row_of(info.name)
            if error is not None:
                if row is not None:
                    self._restore(row, info, f"{info.name} not set: {error}")
                return
            self.infos[info.id] = _with_value(info, result)
            if row is not None:
                self._filling = True
                row.setText(VALUE, value_text(info.type, result))
                self._filling = False
            self.message.emit(f"{info.name} = {value_text(info.type, result)}")

        self.connection.set_param(info.id, value, finished)

    def _restore(self, item: QTreeWidgetItem, info: ParamInfo, text: str) -> None:
        self._filling = True
        item.setText(VALUE, value_text(info.type, self.infos[info.id].value))
        self._filling = False
        self.message.emit(text)

    def save_target(self) -> None:
        self._simple(Connection.save_params, "parameters saved to the target's storage")

    def load_target(self) -> None:
        self._simple(Connection.load_params, "parameters loaded from the target's storage",
                     then=self.refresh)

    def load_defaults(self) -> None:
        self._simple(Connection.default_params, "parameters reset to defaults",
                     then=self.refresh)

    def _simple(self, action: Any, done: str, then: Any = None) -> None:
        def finished(result: Any, error: BaseException | None) -> None:
            self.message.emit(f"failed: {error}" if error is not None else done)
            if error is None and then is not None:
                then()

        action(self.connection, finished)

    # ----- files -----
    def save_file(self, path: str) -> None:
        values = {info.name: info.value for info in self.infos.values() if not info.read_only}
        try:
            with open(path, "w", encoding="utf-8") as out:
                json.dump(values, out, indent=2)
        except OSError as exc:
            self.message.emit(f"cannot write {path}: {exc.strerror or exc}")
            return
        self.message.emit(f"saved {len(values)} parameters to {path}")

    def load_file(self, path: str) -> None:
        try:
            with open(path, encoding="utf-8") as source:
                values = json.load(source)
        except (OSError, json.JSONDecodeError, UnicodeDecodeError) as exc:
            self.message.emit(f"cannot read {path}: {exc}")
            return
        if not isinstance(values, dict):
            self.message.emit(f"{path}: expected an object of parameter name → value")
            return
        by_name = {info.name: info for info in self.infos.values()}
        unknown = [name for name in values if name not in by_name]
        for name, value in values.items():
            if name in by_name and isinstance(value, bool | int | float):
                self.set_value(by_name[name], value)
        if unknown:
            self.message.emit(f"{path}: unknown parameters ignored: {', '.join(unknown)}")

    def _save_file_dialog(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save parameters", "params.json",
                                              "JSON (*.json)")
        if path:
            self.save_file(path)

    def _load_file_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Load parameters", "", "JSON (*.json)")
        if path:
            self.load_file(path)


def _with_value(info: ParamInfo, value: Any) -> ParamInfo:
    from dataclasses import replace

    return replace(info, value=value)
