"""Connecting leaves the user's layout alone: filling the docks with a target's content (the
tuning panel's gain rows, one per controller) must not change the size of any dock."""

from __future__ import annotations

from gui_helpers import wait_connected
from PySide6.QtTest import QTest
from PySide6.QtWidgets import QApplication

from workbench.model.link_worker import LinkSettings


def dock_sizes(window) -> dict[str, tuple[int, int]]:
    sizes = {name: (dock.width(), dock.height()) for name, dock in window.docks.items()}
    sizes["work area"] = (window.work_area.width(), window.work_area.height())
    return sizes


def test_the_docks_keep_their_sizes_when_the_controllers_arrive(qtbot, window, sim_url) -> None:
    QTest.qWaitForWindowExposed(window)
    before = dock_sizes(window)
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    qtbot.waitUntil(lambda: len(window.tuning.rows) >= 6, timeout=10_000)
    qtbot.waitUntil(lambda: "Push" in window.commands.buttons, timeout=10_000)
    # The new rows' layout requests are posted events: deliver them before measuring.
    QApplication.sendPostedEvents()
    QApplication.processEvents()
    assert dock_sizes(window) == before
