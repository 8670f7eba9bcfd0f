"""The window's Edit menu: Undo (Ctrl+Z) and Redo (Ctrl+Shift+Z) of the values written from
the window (in-place edits in the tree and the watch list, "Set value…" of a row's menu).

The stacks are the headless ``ValueUndo``; this module only wires them: it listens to the
connection's recorded writes (delivered in the GUI thread), names the next step in the actions'
texts, and after a write-back shows the value in the tree and the watch list at once. An open
cell editor or a text box keeps its own Ctrl+Z (Qt gives the focused editor the key first).
"""

from __future__ import annotations

from typing import Any

from PySide6.QtGui import QAction, QKeySequence

from workbench.introspect.leaf_values import format_leaf
from workbench.introspect.values import decode_string
from workbench.model.value_undo import ValueUndo, ValueWrite

UNDO_KEY = "Ctrl+Z"
REDO_KEY = "Ctrl+Shift+Z"


class EditMenu:
    """The Edit menu's actions and the undo stacks behind them (``window.edit_menu``)."""

    def __init__(self, window: Any) -> None:
        self.window = window
        self.undo_stack = ValueUndo(window.connection, changed=self._update)
        window.connection.add_write_listener(self.undo_stack.record)
        menu = window.menuBar().addMenu("&Edit")
        # Between File and View, where every desktop program has it.
        actions = window.menuBar().actions()
        if len(actions) > 2:
            window.menuBar().insertMenu(actions[1], menu)
        self.menu = menu
        self.undo_action = QAction("&Undo", window, shortcut=QKeySequence(UNDO_KEY))
        self.undo_action.triggered.connect(self.undo)
        self.redo_action = QAction("&Redo", window, shortcut=QKeySequence(REDO_KEY))
        self.redo_action.triggered.connect(self.redo)
        menu.addAction(self.undo_action)
        menu.addAction(self.redo_action)
        self._update()

    def undo(self) -> None:
        step = self.undo_stack.next_undo()
        if step is None:
            self.window.show_message("nothing to undo")
            return
        self.undo_stack.undo(lambda result, error: self._written(step, result, error,
                                                                 "undone"))

    def redo(self) -> None:
        step = self.undo_stack.next_redo()
        if step is None:
            self.window.show_message("nothing to redo")
            return
        self.undo_stack.redo(lambda result, error: self._written(step, result, error,
                                                                 "redone"))

    def _written(self, step: ValueWrite, result: Any, error: BaseException | None,
                 what: str) -> None:
        if error is not None:
            self.window.show_message(f"{step.path}: not {what}: {error}")
            return
        shown = self._shown(step.path, result)
        tree = self.window.tree
        if shown is not None and tree.model.program is not None:
            tree.model.set_value_text(step.path, shown)
        self.window.watch.refresh()
        self.window.show_message(f"{what}: {step.path} = {shown if shown is not None else result}")

    def _shown(self, path: str, value: Any) -> str | None:
        session = self.window.tree.model.session
        if session is None:
            return None
        node = session.resolve(path)
        if isinstance(value, bytes):
            value = decode_string(value)
        return str(format_leaf(session.codec, node, value))

    def _update(self) -> None:
        following = self.undo_stack.next_undo()
        self.undo_action.setEnabled(following is not None)
        self.undo_action.setText(f"&Undo {following.path} (back to {following.before})"
                                 if following is not None else "&Undo")
        following = self.undo_stack.next_redo()
        self.redo_action.setEnabled(following is not None)
        self.redo_action.setText(f"&Redo {following.path} = {following.after}"
                                 if following is not None else "&Redo")


def add_edit_menu(window: Any) -> EditMenu:
    return EditMenu(window)
