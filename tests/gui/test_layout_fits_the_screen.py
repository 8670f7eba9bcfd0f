"""The default layout on a 1366×768 screen: everything fits, the status bar shows, the plots
are the largest panel, and the window never opens larger than the screen."""

from __future__ import annotations

from gui_helpers import wait_connected
from PySide6.QtCore import QRect
from PySide6.QtTest import QTest

from workbench.model.link_worker import LinkSettings


def test_the_default_layout_fits_1366_by_768_with_nothing_cut(qtbot, window, sim_url) -> None:
    window.resize(1366, 768)
    window.fit_default_layout()
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    QTest.qWait(200)  # the connected panels' layout requests: delivered, then measured
    assert (window.width(), window.height()) == (1366, 768)  # no panel pushed it bigger
    inside = QRect(0, 0, window.width(), window.height())
    bar = window.statusBar()
    assert bar.isVisible() and inside.contains(bar.geometry())
    shown = {n: d for n, d in window.docks.items() if not d.visibleRegion().isEmpty()}
    assert set(shown) >= {"commands", "tree", "watch", "plots", "log", "robot"}
    for name, dock in shown.items():
        assert inside.contains(dock.geometry()), name
        assert dock.width() >= 200 and dock.height() >= 120, (name, dock.size())
    area = {n: d.width() * d.height() for n, d in shown.items()}
    assert max(area, key=area.get) == "plots"
    assert window.docks["commands"].height() < window.docks["plots"].height()
    assert window.estop_button.isVisible()


def test_the_window_is_never_larger_than_the_screen(qtbot, window) -> None:
    free = window.screen().availableGeometry()
    window.resize(free.width() + 600, free.height() + 400)
    window.fit_to_screen()
    assert window.width() <= free.width() and window.height() <= free.height()
