"""Edit › Undo and Redo of values written from the window, with real keys: an in-place edit in
the tree, one in the watch list and a "Set value…" of a row's menu are each undone with Ctrl+Z
(the target holds the value it had before again) and redone with Ctrl+Shift+Z."""

from __future__ import annotations

from gui_helpers import ask, wait_connected
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest
from test_edits_under_refresh import open_editor
from test_plot_row_menus import answer_dialog
from test_row_menus import right_click

from workbench.gui.tree_model import VALUE as TREE_VALUE
from workbench.gui.watch_model import VALUE as WATCH_VALUE
from workbench.model.link_worker import LinkSettings

CTRL = Qt.KeyboardModifier.ControlModifier
SHIFT = Qt.KeyboardModifier.ShiftModifier


def read(qtbot, window, path):
    return ask(qtbot, window, window.connection.read_path, path)


def type_into(editor, text: str) -> None:
    QTest.keyClick(editor, Qt.Key.Key_A, CTRL)
    QTest.keyClicks(editor, text)
    QTest.keyClick(editor, Qt.Key.Key_Return)


def wait_value(qtbot, window, path, value) -> None:
    qtbot.waitUntil(lambda: read(qtbot, window, path) == value, timeout=15000)


def test_a_tree_edit_is_undone_and_redone_with_the_keyboard(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    view, model = window.tree.view, window.tree.model
    path = "fw_cycle_warn_fraction"
    before = read(qtbot, window, path)
    assert before == 0.800000011920929
    assert not window.edit_menu.undo_action.isEnabled()
    index = model.index_of_path(path).siblingAtColumn(TREE_VALUE)
    type_into(open_editor(qtbot, view, index), "0.05")
    wait_value(qtbot, window, path, 0.05000000074505806)
    qtbot.waitUntil(window.edit_menu.undo_action.isEnabled, timeout=5000)
    assert path in window.edit_menu.undo_action.text()

    view.setFocus()
    QTest.keyClick(view, Qt.Key.Key_Z, CTRL)
    wait_value(qtbot, window, path, before)
    qtbot.waitUntil(lambda: model.data(index) == "0.8", timeout=5000)  # shown at once
    assert window.edit_menu.redo_action.isEnabled()
    assert not window.edit_menu.undo_action.isEnabled()

    QTest.keyClick(view, Qt.Key.Key_Z, CTRL | SHIFT)
    wait_value(qtbot, window, path, 0.05000000074505806)
    assert window.edit_menu.undo_action.isEnabled()


def test_watch_edits_and_set_value_are_undone_in_turn(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    watch = window.watch
    watch.model.add_paths(["fw_led_blink_ms"])
    value = watch.model.index(0, WATCH_VALUE)
    qtbot.waitUntil(lambda: watch.model.data(value) == "500", timeout=15000)
    type_into(open_editor(qtbot, watch.view, value), "650")
    wait_value(qtbot, window, "fw_led_blink_ms", 650)

    actions = right_click(qtbot, window, watch.view, watch.model.index(0, 0))

    answer_dialog(window, "720")  # the dialog "Set value…" opens, typed into as a user does
    actions["Set value…"].trigger()
    wait_value(qtbot, window, "fw_led_blink_ms", 720)
    qtbot.waitUntil(lambda: "back to 650" in window.edit_menu.undo_action.text(),
                    timeout=5000)

    window.activateWindow()  # back from the dialog, as the window manager does
    qtbot.waitUntil(window.isActiveWindow, timeout=3000)
    watch.view.setFocus()
    QTest.keyClick(watch.view, Qt.Key.Key_Z, CTRL)
    wait_value(qtbot, window, "fw_led_blink_ms", 650)
    QTest.keyClick(watch.view, Qt.Key.Key_Z, CTRL)
    wait_value(qtbot, window, "fw_led_blink_ms", 500)
    qtbot.waitUntil(lambda: watch.model.data(value) == "500", timeout=15000)
