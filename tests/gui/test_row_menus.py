"""The right-click menu of the tree's and the watch list's rows, opened with the mouse."""

from __future__ import annotations

from gui_helpers import wait_connected
from PySide6.QtCore import Qt
from PySide6.QtGui import QContextMenuEvent, QGuiApplication
from PySide6.QtWidgets import QApplication

from workbench.model.link_worker import LinkSettings


def right_click(qtbot, window, view, index):
    view.scrollTo(index)
    window.row_menu = None
    centre = view.visualRect(index).center()
    qtbot.mouseClick(view.viewport(), Qt.MouseButton.LeftButton, pos=centre)
    # The event a right click becomes (QTest's mouse events skip that step of the platform).
    QApplication.sendEvent(view.viewport(), QContextMenuEvent(
        QContextMenuEvent.Reason.Mouse, centre, view.viewport().mapToGlobal(centre)))
    qtbot.waitUntil(lambda: window.row_menu is not None, timeout=3000)
    return {a.text(): a for a in window.row_menu.actions() if a.text()}


def test_tree_and_watch_rows_offer_watch_plot_copy_and_show_in_tree(
        qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    tree = window.tree
    index = tree.model.index_of_path("fw_led_blink_ms")
    actions = right_click(qtbot, window, tree.view, index)
    assert {"Add to watch list", "Plot", "Plot in a new plot", "Copy path", "Copy value",
            "Read now", "Set value…"} <= set(actions)
    actions["Add to watch list"].trigger()
    assert [e.path for e in window.watch.model.watch.entries] == ["fw_led_blink_ms"]
    actions["Copy path"].trigger()
    assert QGuiApplication.clipboard().text() == "fw_led_blink_ms"
    actions["Plot in a new plot"].trigger()
    assert [c.path for c in window.plots.views[0].state.curves] == ["fw_led_blink_ms"]

    watch = window.watch
    actions = right_click(qtbot, window, watch.view, watch.model.index(0, 0))
    assert "Show in tree" in actions
    actions["Show in tree"].trigger()
    current = tree.model.item(tree.view.currentIndex())
    assert current is not None and current.node.path == "fw_led_blink_ms"
