"""Real mouse and keys in a real X server: the window opens within the 1366x768 screen with
its status bar on it, a drag from the tree onto the plots draws samples, an edit with the
live refresh on is written and read back, a watch format is picked from its drop-down. Run by
``tests/gui/test_real_x_server.py`` (not collected on its own: the name does not start with
``test_``)."""

from __future__ import annotations

import os

import pytest
from gui_helpers import wait_connected
from PySide6.QtCore import QPoint, Qt, QTimer
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication
from test_edits_under_refresh import (  # the same cases, now with a real X server
    test_a_tree_edit_survives_the_live_refresh_and_is_written,
    test_a_watch_format_is_picked_with_the_mouse,
)

from workbench.model.link_worker import LinkSettings

__all__ = ["test_a_tree_edit_survives_the_live_refresh_and_is_written",
           "test_a_watch_format_is_picked_with_the_mouse"]

LEFT = Qt.MouseButton.LeftButton


@pytest.fixture(autouse=True)
def _in_x_server() -> None:
    assert os.environ.get("WORKBENCH_X_DISPLAY"), "run by tests/gui/test_real_x_server.py"
    assert QApplication.platformName() == "xcb"


@pytest.fixture
def window(window):
    """The suite's window, sized to the screen as ``workbench gui`` sizes it."""
    window.size_to_screen()
    QTest.qWaitForWindowExposed(window)
    return window


def test_the_window_opens_within_the_screen(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    screen = window.screen().availableGeometry()
    assert (screen.width(), screen.height()) == (1366, 768)
    assert screen.contains(window.frameGeometry())
    bar = window.statusBar()
    corner = bar.mapToGlobal(bar.rect().bottomRight())
    assert bar.isVisible() and screen.contains(corner)
    assert window.estop_button.isVisible()
    assert screen.contains(window.estop_button.mapToGlobal(window.estop_button.rect().center()))


def test_a_tree_row_dragged_onto_the_plots_is_drawn(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    view, model = window.tree.view, window.tree.model
    index = model.index_of_path("sched_stats")
    view.scrollTo(index)
    start = view.visualRect(index).center()
    zone = window.plots.drop_zone
    qtbot.waitUntil(zone.isVisible, timeout=5000)
    target = zone.rect().center()

    def drop() -> None:  # runs inside the drag's own event loop
        for step in range(1, 6):
            QTest.mouseMove(zone, target + QPoint(step, 0))
        QTest.mouseRelease(zone, LEFT, Qt.KeyboardModifier.NoModifier, target + QPoint(5, 0))

    QTest.mousePress(view.viewport(), LEFT, Qt.KeyboardModifier.NoModifier, start)
    QTimer.singleShot(300, drop)
    distance = QApplication.startDragDistance() + 5
    for step in range(1, 4):  # the drag starts here and returns once dropped
        QTest.mouseMove(view.viewport(), start + QPoint(step * distance, 0))
    qtbot.waitUntil(lambda: len(window.plots.views) == 1, timeout=5000)
    plot = window.plots.views[0]
    paths = [c.path for c in plot.state.curves]
    assert "sched_stats.cycle_counter" in paths

    def drawn() -> int:
        x, _y = plot.items["sched_stats.cycle_counter"].getData()
        return 0 if x is None else len(x)

    qtbot.waitUntil(lambda: drawn() > 10, timeout=15000)
