"""The right-click menu of a plot's curves, on its legend row and on its row of the statistics
table, opened with the mouse and its actions picked with it."""

from __future__ import annotations

from gui_helpers import ask, wait_connected
from PySide6.QtCore import QPoint, Qt, QTimer
from PySide6.QtGui import QContextMenuEvent, QGuiApplication
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication, QInputDialog, QLineEdit

from workbench.model.link_worker import LinkSettings

BLINK, FRACTION = "fw_led_blink_ms", "fw_cycle_warn_fraction"


def right_click_at(qtbot, window, widget, pos: QPoint) -> dict:
    window.row_menu = None
    qtbot.mouseClick(widget, Qt.MouseButton.RightButton, pos=pos)
    # The event a right click becomes (QTest's mouse events skip that step of the platform).
    QApplication.sendEvent(widget, QContextMenuEvent(
        QContextMenuEvent.Reason.Mouse, pos, widget.mapToGlobal(pos)))
    qtbot.waitUntil(lambda: window.row_menu is not None and window.row_menu.isVisible(),
                    timeout=3000)
    return {a.text(): a for a in window.row_menu.actions() if a.text()}


def pick(qtbot, window, actions: dict, text: str) -> None:
    """Click the menu's item ``text`` with the mouse."""
    menu = window.row_menu
    centre = menu.actionGeometry(actions[text]).center()
    qtbot.mouseMove(menu, centre)
    qtbot.mouseClick(menu, Qt.MouseButton.LeftButton, pos=centre)
    qtbot.waitUntil(lambda: not menu.isVisible(), timeout=3000)


def answer_dialog(window, text: str) -> QTimer:
    """Type ``text`` and Enter into the next dialog asking for text, once it opens (it runs
    modally, so this waits on a timer of the dialog's event loop)."""
    timer = QTimer(window)

    def answer() -> None:
        dialog = QApplication.activeModalWidget()
        if not isinstance(dialog, QInputDialog):
            return
        timer.stop()
        box = dialog.findChild(QLineEdit)
        QTest.keyClicks(box, text)
        QTest.keyClick(box, Qt.Key.Key_Return)

    timer.timeout.connect(answer)
    timer.start(50)
    return timer


def legend_row(view, path: str) -> QPoint:
    for sample, label in view.legend.items:
        if view.items.get(path) is sample.item:
            return view.mapFromScene(label.sceneBoundingRect().center())
    raise AssertionError(f"no legend row for {path}")


def test_a_legend_row_offers_the_row_actions_and_removes_its_curve(
        qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    plots = window.plots
    view = plots.add_plot([BLINK, FRACTION])
    qtbot.waitUntil(lambda: plots.store.count(BLINK) > 0 and plots.store.count(FRACTION) > 0,
                    timeout=15000)
    qtbot.waitUntil(lambda: len(view.legend.items) == 2, timeout=3000)

    actions = right_click_at(qtbot, window, view.viewport(), legend_row(view, BLINK))
    assert {"Add to watch list", "Plot in a new plot", "Copy path", "Copy value", "Read now",
            "Set value…", "Show in tree", "Remove from plot"} <= set(actions)
    assert not view.getViewBox().menu.isVisible()  # the plot area's own menu stays shut
    pick(qtbot, window, actions, "Copy value")
    assert QGuiApplication.clipboard().text() == "500"  # its newest sample

    actions = right_click_at(qtbot, window, view.viewport(), legend_row(view, BLINK))
    pick(qtbot, window, actions, "Add to watch list")
    assert [e.path for e in window.watch.model.watch.entries] == [BLINK]

    actions = right_click_at(qtbot, window, view.viewport(), legend_row(view, FRACTION))
    pick(qtbot, window, actions, "Copy path")
    assert QGuiApplication.clipboard().text() == FRACTION

    actions = right_click_at(qtbot, window, view.viewport(), legend_row(view, BLINK))
    pick(qtbot, window, actions, "Plot in a new plot")
    assert [[c.path for c in v.state.curves] for v in plots.views] == [[BLINK, FRACTION],
                                                                        [BLINK]]

    actions = right_click_at(qtbot, window, view.viewport(), legend_row(view, BLINK))
    pick(qtbot, window, actions, "Remove from plot")
    assert [[c.path for c in v.state.curves] for v in plots.views] == [[FRACTION], [BLINK]]
    assert len(view.legend.items) == 1


def test_a_statistics_row_sets_the_value_and_shows_it_in_the_tree(
        qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    plots = window.plots
    plots.add_plot([FRACTION, BLINK])
    qtbot.waitUntil(lambda: BLINK in plots.readout_paths, timeout=15000)
    readout = plots.readout
    row = plots.readout_paths.index(BLINK)
    line = readout.fontMetrics().lineSpacing()
    at = QPoint(20, readout.contentsRect().top() + row * line + line // 2)
    assert plots.readout_row_at(at.y()) == BLINK

    actions = right_click_at(qtbot, window, readout, at)
    pick(qtbot, window, actions, "Show in tree")
    current = window.tree.model.item(window.tree.view.currentIndex())
    assert current is not None and current.node.path == BLINK

    actions = right_click_at(qtbot, window, readout, at)

    answer_dialog(window, "640")
    pick(qtbot, window, actions, "Set value…")
    qtbot.waitUntil(lambda: ask(qtbot, window, window.connection.read_path, BLINK) == 640,
                    timeout=15000)
    qtbot.waitUntil(lambda: plots.store.value_at(BLINK, float("inf")) == 640, timeout=15000)

    actions = right_click_at(qtbot, window, readout, at)
    pick(qtbot, window, actions, "Read now")
    qtbot.waitUntil(lambda: window.statusBar().currentMessage() == f"{BLINK} = 640",
                    timeout=15000)
    actions = right_click_at(qtbot, window, readout, at)
    pick(qtbot, window, actions, "Remove from plot")
    assert [c.path for c in plots.views[0].state.curves] == [FRACTION]
