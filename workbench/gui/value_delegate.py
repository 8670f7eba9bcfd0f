"""Type-aware cell editors for variable values: enum drop-downs, check boxes, text otherwise.

The tree and the watch list share this delegate; it asks its ``node_for`` callback which
variable a cell shows and picks the editor from the variable's type. Whatever the editor,
the model receives text, which the introspection codec parses (numbers in any base, floats,
enum names, ``true``/``false``, quoted strings for ``char`` arrays).

An open editor is filled from the model once, when it opens: the tree's and the watch list's
refreshes change the cells many times a second, and Qt hands every change of a cell to its
open editor, which would reset what the user is typing (and then write the old text). A pick
from a drop-down is committed at once, so a refresh cannot undo it either.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QModelIndex, QPersistentModelIndex, Qt
from PySide6.QtWidgets import QCheckBox, QComboBox, QStyledItemDelegate, QWidget

from workbench.introspect.program import Node
from workbench.introspect.values import Codec

NodeLookup = Callable[[QModelIndex | QPersistentModelIndex], Node | None]


_FILLED = "workbenchEditorFilled"


class KeepEditorDelegate(QStyledItemDelegate):
    """A delegate whose open editors are filled once, and whose drop-downs commit on a pick."""

    def setEditorData(self, editor: QWidget, index: Any) -> None:
        if editor.property(_FILLED):
            return  # a refresh of the cell under an open editor: the user's text wins
        editor.setProperty(_FILLED, True)
        self.fill_editor(editor, index)

    def fill_editor(self, editor: QWidget, index: Any) -> None:
        super().setEditorData(editor, index)

    def commit_on_pick(self, box: QComboBox) -> None:
        def picked(_: int) -> None:
            self.commitData.emit(box)
            self.closeEditor.emit(box, QStyledItemDelegate.EndEditHint.NoHint)

        box.activated.connect(picked)


class ValueDelegate(KeepEditorDelegate):
    def __init__(self, node_for: NodeLookup, parent: Any = None) -> None:
        super().__init__(parent)
        self.node_for = node_for

    def createEditor(self, parent: QWidget, option: Any, index: Any) -> QWidget:
        node = self.node_for(index)
        kind = Codec.leaf_kind(node.type) if node is not None else "other"
        if kind == "enum" and node is not None:
            box = QComboBox(parent)
            box.setEditable(True)  # a value without an enumerator can still be typed
            for value, name in sorted(node.type.strip().enumerators.items()):
                box.addItem(name, value)
            self.commit_on_pick(box)
            return box
        if kind == "bool":
            check = QCheckBox(parent)
            check.setAutoFillBackground(True)
            return check
        return super().createEditor(parent, option, index)

    def fill_editor(self, editor: QWidget, index: Any) -> None:
        text = str(index.data(Qt.ItemDataRole.EditRole) or "")
        if isinstance(editor, QComboBox):
            found = editor.findText(text)
            if found >= 0:
                editor.setCurrentIndex(found)
            else:
                editor.setEditText(text)
        elif isinstance(editor, QCheckBox):
            editor.setChecked(text == "true")
        else:
            super().fill_editor(editor, index)

    def setModelData(self, editor: QWidget, model: Any, index: Any) -> None:
        if isinstance(editor, QComboBox):
            model.setData(index, editor.currentText(), Qt.ItemDataRole.EditRole)
        elif isinstance(editor, QCheckBox):
            model.setData(index, "true" if editor.isChecked() else "false",
                          Qt.ItemDataRole.EditRole)
        else:
            super().setModelData(editor, model, index)
