"""What a sweeping window saves per frame changes nothing seen: the stacked time axes get
pyqtgraph's ticks (worked out once for all of them), the cursor labels stay upright where
pyqtgraph puts them, the values at cursor A are each variable's value held there (one binary
search per shared time array), and the log caption changes without a layout.
"""

from __future__ import annotations

from pathlib import Path

import pyqtgraph as pg
from PySide6.QtCore import QEvent, QObject
from test_recording_offline import fall

from workbench.gui.plots.plot_view import SharedTicksAxis
from workbench.gui.recording import RecordingWindow
from workbench.record import open_recording


def test_stacked_time_axes_share_ticks_equal_to_pyqtgraphs(qtbot, monkeypatch) -> None:
    first, second = SharedTicksAxis("bottom"), SharedTicksAxis("bottom")
    asked = []
    own = pg.AxisItem.tickValues

    def counted(self, lo, hi, size):
        asked.append((lo, hi, size))
        return own(self, lo, hi, size)

    monkeypatch.setattr(pg.AxisItem, "tickValues", counted)
    plain = pg.AxisItem("bottom")
    for lo, hi, size in ((12.5, 22.5, 1300.0), (12.5, 22.5, 1300.0), (17.4, 27.4, 1300.0),
                         (0.0, 600.0, 1300.0), (0.0, 600.0, 640.0)):
        asked.clear()
        a, b = first.tickValues(lo, hi, size), second.tickValues(lo, hi, size)
        assert len(asked) <= 1  # the second axis asked for the same: not worked out again
        assert a == b == own(plain, lo, hi, size)
        a[0][1].append(-1.0)  # one axis's copy changed: not the others'
        assert second.tickValues(lo, hi, size) == own(plain, lo, hi, size)
    first.setTickSpacing(5.0, 1.0)  # another spacing: other ticks
    assert first.tickValues(0.0, 20.0, 1300.0) == own(first, 0.0, 20.0, 1300.0)
    assert first.tickValues(0.0, 20.0, 1300.0) != second.tickValues(0.0, 20.0, 1300.0)


def open_window(qtbot, tmp_path: Path, overlay: bool = False) -> RecordingWindow:
    win = RecordingWindow(open_recording(fall(tmp_path / "a.mcap", seconds=20.0)))
    qtbot.addWidget(win)
    if overlay:
        win.overlay(open_recording(fall(tmp_path / "b.mcap", push_s=4.0, seconds=9.0)))
    win.resize(1200, 800)
    win.show()
    win.plots.add_plot(["motion_targets[3]"])
    return win


def test_cursor_labels_stay_upright_as_pyqtgraph_keeps_them(qtbot, tmp_path: Path) -> None:
    win = open_window(qtbot, tmp_path)
    plots = win.plots
    for t0, t1 in ((1.0, 3.0), (2.0, 4.0), (2.5, 4.5), (0.0, 20.0), (5.0, 5.5)):
        plots.show_range(t0, t1)  # slid, then zoomed out and in: scales that change
        plots.set_cursor_positions(t0 + (t1 - t0) / 2, t0 + 0.75 * (t1 - t0))
        plots.refresh()
        qtbot.wait(1)
        for view in plots.views:
            for line in view.cursors:
                label = line.label
                kept = label.transform()
                pg.InfLineLabel.updateTransform(label, force=True)  # pyqtgraph's, afresh
                assert label.transform() == kept


class Layouts(QObject):
    def __init__(self) -> None:
        super().__init__()
        self.count = 0

    def eventFilter(self, _watched: QObject, event: QEvent) -> bool:
        if event.type() == QEvent.Type.LayoutRequest:
            self.count += 1
        return False


def test_the_values_and_log_at_cursor_a(qtbot, tmp_path: Path) -> None:
    win = open_window(qtbot, tmp_path, overlay=True)
    store = win.plots.store
    keys = list(win.value_rows())
    assert "B: attitude_state.pitch" in keys and "attitude_state.pitch" in keys
    win.at_cursor(1.0)
    qtbot.wait(20)  # the window's own layouts done
    layouts = Layouts()
    box = win.log_label.parentWidget()
    box.installEventFilter(layouts)
    for t in (-1.0, 0.0, 0.005, 2.999, 3.0, 3.45, 8.99, 9.5, 19.99, 25.0):
        win.at_cursor(t)
        for key, text in win.value_rows().items():
            value = store.value_at(key, t)
            assert text == ("" if value is None else f"{value:.6g}"), (key, t)
        assert win.log_label.text().startswith(f"log at A = {t:.3f} s: ")
        qtbot.wait(1)
    assert layouts.count == 0  # the caption's text changed ten times: nothing laid out again
    win.show_segment(0)  # another store: the rows found again in it
    win.at_cursor(3.45)
    assert win.value_rows()["attitude_state.pitch"] == \
        f"{win.plots.store.value_at('attitude_state.pitch', 3.45):.6g}"


def test_a_legend_row_drawn_from_its_cache_shows_a_new_colour(qtbot, tmp_path: Path) -> None:
    from PySide6.QtGui import QColor

    win = open_window(qtbot, tmp_path)
    view = win.plots.views[0]
    sample, label = view.legend.items[0]
    assert sample.cacheMode() == label.item.cacheMode() != sample.CacheMode.NoCache

    def colours() -> set[str]:
        image = view.grab(sample.sceneBoundingRect().toAlignedRect()).toImage()
        return {QColor(image.pixel(x, y)).name() for x in range(image.width())
                for y in range(image.height())}

    def shows(colour: str) -> bool:  # to within antialiasing's blend with the background
        want = QColor(colour)
        return any(max(abs(c.red() - want.red()), abs(c.green() - want.green()),
                       abs(c.blue() - want.blue())) <= 12 for c in map(QColor, colours()))

    assert not shows("#12ab34")
    curve = view.state.curves[0]
    curve.color = "#12ab34"
    view.rebuild()
    qtbot.waitUntil(lambda: shows("#12ab34"))


def test_a_moved_window_repaints_whole_and_a_cursor_step_its_strips(qtbot, tmp_path: Path
                                                                     ) -> None:
    from PySide6.QtWidgets import QGraphicsView

    modes = QGraphicsView.ViewportUpdateMode
    win = open_window(qtbot, tmp_path)
    plots = win.plots
    plots.show_range(2.0, 4.0)  # every curve drawn anew: the whole plot is repainted anyway
    assert {v.viewportUpdateMode() for v in plots.views} == {modes.FullViewportUpdate}
    qtbot.waitUntil(lambda: {v.viewportUpdateMode() for v in plots.views}
                    == {modes.MinimalViewportUpdate})  # once painted: minimal again
    plots.set_cursor_positions(3.0, 3.5)
    plots.refresh()  # the window did not move: no curve drawn anew
    assert {v.viewportUpdateMode() for v in plots.views} == {modes.MinimalViewportUpdate}
