"""Keyboard control of the window: emergency stop and pause from anywhere, the shortcuts
list and About under Help; the big emergency stop control is always in the toolbar."""

from __future__ import annotations

from gui_helpers import ask, wait_connected
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

from workbench import __version__
from workbench.gui.window_help import shortcut_rows
from workbench.model.link_worker import LinkSettings

CTRL = Qt.KeyboardModifier.ControlModifier


def test_emergency_stop_and_pause_answer_the_keyboard_from_any_panel(
        qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    assert window.estop_button.isVisible() and window.estop_button.text() == "EMERGENCY STOP"
    assert window.estop_button.height() >= 24
    assert not ask(qtbot, window, window.connection.motion_state).estop
    window.activateWindow()
    window.tree.search.setFocus()  # typing in a panel: the keys still reach the window
    QTest.keyClick(window.tree.search, Qt.Key.Key_Space, CTRL)
    qtbot.waitUntil(lambda: ask(qtbot, window, window.connection.motion_state).estop,
                    timeout=10000)
    assert window.tree.search.text() == ""

    QTest.keyClick(window.watch.path_box, Qt.Key.Key_P, CTRL)
    assert window.plots.paused and window.plots.pause_action.isChecked()
    QTest.keyClick(window.watch.path_box, Qt.Key.Key_P, CTRL)
    assert not window.plots.paused


def test_help_lists_the_shortcuts_and_about_names_the_version(qtbot, window) -> None:
    rows = dict((what, keys) for keys, what in shortcut_rows(window))
    assert rows["Connect"] == "Ctrl+K" and rows["EMERGENCY STOP"] == "Ctrl+Space"
    assert rows["Pause plots"] == "Ctrl+P" and rows["Keyboard shortcuts"] == "F1"
    QTest.keyClick(window, Qt.Key.Key_F1)
    qtbot.waitUntil(lambda: getattr(window, "help_box", None) is not None
                    and window.help_box.isVisible(), timeout=3000)
    assert "Ctrl+Space" in window.help_box.text()
    window.help_box.close()
    window.help_actions["about"].trigger()
    assert __version__ in window.help_box.text()
