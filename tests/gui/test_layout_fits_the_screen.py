"""The default layout at the smallest screen it must fit (1366x768) and at the default size:
the plots are the largest panel, no dock is squeezed below what its content needs, the
command strip shows every group without scrolling, and stacked plots and the tuning panel's
result plot get usable heights. (That the window opens within a real screen is checked in a
real X server: ``xserver/x_cases.py``.)"""

from __future__ import annotations

import pytest
from gui_helpers import wait_connected
from PySide6.QtCore import QRect, Qt
from PySide6.QtWidgets import QApplication

from workbench.model.link_worker import LinkSettings

# (window size, least height of each of two stacked plots, least height of the tuning plot)
SIZES = [((1366, 768), 80, 60), ((1600, 1000), 180, 180)]


def settle(qtbot) -> None:
    QApplication.sendPostedEvents()
    QApplication.processEvents()
    qtbot.wait(50)  # the posted layout requests of the panels' new rows
    QApplication.sendPostedEvents()
    QApplication.processEvents()


@pytest.mark.parametrize(("size", "plot_px", "tuning_px"), SIZES)
def test_the_default_layout_fits_and_gives_the_plots_the_room(
        qtbot, window, sim_url, size, plot_px, tuning_px) -> None:
    window.resize(*size)
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    qtbot.waitUntil(lambda: "Push" in window.commands.buttons, timeout=10_000)
    window.plots.add_plot(["walk_state.sway"])
    window.plots.add_plot(["robot_gyro_rad_s[0]"])
    settle(qtbot)
    assert (window.width(), window.height()) == size

    inside = QRect(0, 0, window.width(), window.height())
    panels = {name: dock for name, dock in window.docks.items() if dock.isVisible()}
    for name, dock in panels.items():
        assert inside.contains(dock.geometry()), name
        needed = dock.widget().minimumSizeHint()
        assert dock.widget().width() >= needed.width(), name
        assert dock.widget().height() >= needed.height(), name
    assert inside.contains(window.statusBar().geometry())
    work = window.work_area.width() * window.work_area.height()
    for name, dock in panels.items():
        assert work > dock.width() * dock.height(), f"{name} is larger than the plots"

    strip = window.commands
    assert not strip.scroll.horizontalScrollBar().isVisible()
    assert strip.inner.sizeHint().height() <= strip.scroll.viewport().height()
    assert strip.inner.sizeHint().width() <= strip.scroll.viewport().width()

    heights = [view.height() for view in window.plots.views]
    assert len(heights) == 2 and min(heights) >= plot_px, heights

    tabs = window.work_area.tabBar()
    qtbot.mouseClick(tabs, Qt.MouseButton.LeftButton, pos=tabs.tabRect(2).center())
    settle(qtbot)
    assert window.tuning.isVisible()
    assert window.tuning.plot.height() >= tuning_px
    assert window.tuning.table.height() >= window.tuning.table.horizontalHeader().height() * 2
