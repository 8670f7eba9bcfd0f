"""Scrubbing a recording offline: a cursor step repaints the curves' strips only, and draws
there exactly what a whole repaint draws; the statistics come from block summaries.

The recording is ``test_recording_offline``'s fall, written by ``RecordingWriter``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QRectF
from PySide6.QtGui import QColor, QImage, QPainter
from PySide6.QtWidgets import QStyleOptionGraphicsItem
from test_recording_offline import fall

from workbench.gui.recording import RecordingWindow
from workbench.gui.recording.offline_view import StripCurve
from workbench.plots.analysis import statistics
from workbench.record import open_recording

PITCH = "attitude_state.pitch"


def open_window(qtbot, tmp_path: Path) -> RecordingWindow:
    win = RecordingWindow(open_recording(fall(tmp_path / "a.mcap", seconds=60.0)))
    qtbot.addWidget(win)
    win.resize(1200, 800)
    win.show()
    qtbot.waitUntil(lambda: len(win.plots.views[0].items[PITCH].getData()[0]) > 0)
    return win


def painted(view, item, strip: QRectF, *, whole: bool) -> QImage:
    """``item`` painted as the view paints it, clipped to ``strip`` (item coordinates):
    by ``StripCurve.paint`` told of the strip, or by pyqtgraph's own paint of the whole."""
    image = QImage(view.viewport().size(), QImage.Format.Format_ARGB32_Premultiplied)
    image.fill(QColor("white"))
    painter = QPainter(image)
    painter.setTransform(item.deviceTransform(view.viewportTransform()))
    painter.setClipRect(strip)
    option = QStyleOptionGraphicsItem()
    option.exposedRect = strip if not whole else item.boundingRect()  # no system clip here
    (pg.PlotCurveItem.paint if whole else StripCurve.paint)(item, painter, option, None)
    painter.end()
    return image


def test_a_strip_is_drawn_as_the_whole_curve_draws_it_there(qtbot, tmp_path: Path) -> None:
    win = open_window(qtbot, tmp_path)
    view = win.plots.views[0]
    item = view.items[PITCH]
    assert isinstance(item, StripCurve)
    bounds = item.boundingRect()
    x, y = item.getData()
    cases = [(x, y)]
    holed = y.copy()
    holed[len(y) // 2] = np.nan  # a gap in the line: drawn with connect="finite"
    cases.append((x, holed))
    for data in cases:
        item.show_data(*data)
        for left in (0.0, 29.7, 59.0):
            strip = QRectF(left, bounds.top(), 0.9, bounds.height())
            before = item.strip_paints
            mine = painted(view, item, strip, whole=False)
            assert item.strip_paints == before + 1, "the strip was not drawn on its own"
            assert mine == painted(view, item, strip, whole=True)
            assert mine != painted(view, item, QRectF(), whole=False) or left > 58, \
                "nothing drawn: the comparison would not see a difference"


def test_a_cursor_step_repaints_strips_and_updates_the_figures(qtbot, tmp_path: Path) -> None:
    win = open_window(qtbot, tmp_path)
    plots = win.plots
    item = plots.views[0].items[PITCH]
    # Scrubbing: cursor A steps on while B stays; once the window has settled (its first
    # frames are whole repaints) the curves draw the strips the cursor uncovered.
    steps = iter(np.arange(5.0, 40.0, 0.25))

    def scrub() -> bool:
        plots.set_cursor_positions(float(next(steps)), 50.0)
        return item.strip_paints > 0

    qtbot.waitUntil(scrub)
    plots.set_cursor_positions(12.0, 50.0)
    col = win.recording.segments[0][PITCH]
    at = float(col.v[np.searchsorted(col.t, 12.0, "right") - 1])
    qtbot.waitUntil(lambda: win.value_rows()[PITCH] == f"{at:.6g}")
    # The statistics between the cursors, from the block summaries, as on the samples.
    qtbot.waitUntil(lambda: "A = 12.0000 s" in plots.readout.text())
    s = statistics(col.t, col.v, 12.0, 50.0)
    row = next(r for r in plots.readout_rows() if PITCH in r)
    assert row.split()[1:6] == [f"{x:.4g}" for x in (s.minimum, s.maximum, s.mean, s.std,
                                                      s.rms)]
