"""Edits in the tree and the watch list while their refresh runs, with real mouse and keys.

A refresh must not touch a cell whose editor is open (its text would be reset while the user
types, and the old text written on Enter), and a watch format picked from the combo with the
mouse must stick.
"""

from __future__ import annotations

from gui_helpers import ask, wait_connected
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QComboBox, QLineEdit

from workbench.gui.tree_model import VALUE as TREE_VALUE
from workbench.gui.watch_model import FORMAT as WATCH_FORMAT
from workbench.gui.watch_model import VALUE as WATCH_VALUE
from workbench.model.link_worker import LinkSettings


def open_editor(qtbot, view, index, kind=QLineEdit):
    """Double-click the cell ``index`` of ``view`` and return the editor that opens."""
    view.scrollTo(index)
    centre = view.visualRect(index).center()
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton, pos=centre)
    qtbot.mouseDClick(view.viewport(), Qt.MouseButton.LeftButton, pos=centre)
    qtbot.waitUntil(lambda: any(w.isVisible() for w in view.findChildren(kind)),
                    timeout=3000)
    return next(w for w in view.findChildren(kind) if w.isVisible())


def test_a_tree_edit_survives_the_live_refresh_and_is_written(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    panel, view, model = window.tree, window.tree.view, window.tree.model
    panel.rate_box.setValue(20.0)
    qtbot.mouseClick(panel.live_box, Qt.MouseButton.LeftButton,
                     pos=panel.live_box.rect().center())
    assert panel.live_box.isChecked()
    index = model.index_of_path("fw_cycle_warn_fraction").siblingAtColumn(TREE_VALUE)
    view.scrollTo(index)  # the live refresh reads the rows in view
    qtbot.waitUntil(lambda: model.data(index) == "0.8", timeout=15000)
    editor = open_editor(qtbot, view, index)
    QTest.keyClick(editor, Qt.Key.Key_A, Qt.KeyboardModifier.ControlModifier)
    for char in "0.05":  # as a person types: the live refresh runs between the keys
        before = panel.live_reads
        QTest.keyClicks(editor, char)
        qtbot.waitUntil(lambda b=before: panel.live_reads >= b + 2, timeout=15000)
    assert editor.text() == "0.05"
    QTest.keyClick(editor, Qt.Key.Key_Return)
    qtbot.waitUntil(lambda: model.data(index) == "0.05", timeout=15000)
    assert ask(qtbot, window, window.connection.read_path, "fw_cycle_warn_fraction") \
        == 0.05000000074505806  # the float nearest 0.05


def test_a_watch_format_is_picked_with_the_mouse(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    panel, view, model = window.watch, window.watch.view, window.watch.model
    panel.set_rate(20.0)
    model.add_paths(["fw_led_blink_ms"])
    value = model.index(0, WATCH_VALUE)
    qtbot.waitUntil(lambda: model.data(value) == "500", timeout=15000)
    box = open_editor(qtbot, view, model.index(0, WATCH_FORMAT), QComboBox)
    before = panel.refreshes
    qtbot.waitUntil(lambda: panel.refreshes >= before + 2, timeout=15000)  # the editor stays
    assert box.isVisible()
    qtbot.mouseClick(box, Qt.MouseButton.LeftButton, pos=box.rect().center())
    popup = box.view()
    qtbot.waitUntil(popup.isVisible, timeout=3000)
    before = panel.refreshes
    qtbot.waitUntil(lambda: panel.refreshes >= before + 2, timeout=15000)
    # A combo box takes a release that comes within the double-click interval of the click
    # that opened its popup as the end of that click, not as a pick: the user's hand needs
    # that long to travel to the item anyway.
    qtbot.wait(QApplication.doubleClickInterval() + 100)
    row = popup.model().index(box.findText("hex"), 0)
    popup.scrollTo(row)
    target = popup.visualRect(row).center()
    qtbot.mouseMove(popup.viewport(), target)  # the pointer travels to the item, then clicks
    qtbot.mouseClick(popup.viewport(), Qt.MouseButton.LeftButton, pos=target)
    qtbot.waitUntil(lambda: model.watch.entries[0].fmt == "hex", timeout=3000)
    assert model.data(value) == "0x01f4"
    before = panel.refreshes
    qtbot.waitUntil(lambda: panel.refreshes >= before + 2, timeout=15000)
    assert model.data(model.index(0, WATCH_FORMAT)) == "hex"
