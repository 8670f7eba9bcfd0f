"""The protocol log at the debug level, read by a person: periodic frames summarised, frame
lines in columns, and a view that stays where it was scrolled to while frames pour in."""

from __future__ import annotations

import re

from gui_helpers import wait_connected
from PySide6.QtCore import Qt
from PySide6.QtTest import QTest

from workbench.model.link_worker import LinkSettings
from workbench.model.records import LogLevel


def test_the_debug_log_summarises_stream_frames_and_keeps_its_place(
        qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    panel = window.log_panel
    panel.level_box.setCurrentIndex(panel.level_box.findData(LogLevel.DEBUG))
    window.plots.add_plot(["sched_stats.cycle_counter"])  # the firmware streams it
    qtbot.waitUntil(lambda: any(re.search(r"STREAM_DATA ×\d+/s", line)
                                for line in panel.shown_lines()), timeout=30000)
    each = [line for line in panel.shown_lines()
            if "STREAM_DATA" in line and "×" not in line]
    assert each == []  # one summary a second, not a line per frame
    frame = next(line for line in panel.shown_lines() if " HELLO " in line)
    assert re.search(r"PC → FW HELLO +seq=\d+ +len=\d+", frame)

    view = panel.view
    assert view.horizontalScrollBar().value() == 0  # the time column in view, not cut
    for _ in range(3):  # pressed by the user: the view moves up and sideways
        QTest.keyClick(view, Qt.Key.Key_PageUp)
    bar, side = view.verticalScrollBar(), view.horizontalScrollBar()
    qtbot.waitUntil(lambda: bar.maximum() > bar.value(), timeout=5000)
    side.setValue(side.maximum() // 2 or 0)
    place = (bar.value(), side.value())
    lines = len(panel.shown_lines())
    qtbot.waitUntil(lambda: len(panel.shown_lines()) > lines + 2, timeout=30000)
    assert (bar.value(), side.value()) == place

    qtbot.mouseClick(panel.each_box, Qt.MouseButton.LeftButton,
                     pos=panel.each_box.rect().center())
    qtbot.waitUntil(lambda: sum("STREAM_DATA" in line and "×" not in line
                                for line in panel.shown_lines()) > 5, timeout=30000)
