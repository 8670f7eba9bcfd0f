"""A recording opened offline in the window: plots, cursors, statistics, edge search, XY,
the variables and log at the cursor, an overlay aligned at the push, and opening by a drop.

The recording is written by ``RecordingWriter`` as a capture would: a pitch that stays near
zero until a push at 3.0 s (4.0 s in the second one), then falls; a log line as it falls.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from PySide6.QtCore import QMimeData, QPointF, Qt, QUrl
from PySide6.QtGui import QDragEnterEvent, QDropEvent

from workbench.gui.recording import RecordingWindow
from workbench.record import RecordingWriter, Variable, open_recording
from workbench.record.overlay import lines_until

PERIOD = 0.01


def fall(path: Path, push_s: float = 3.0, seconds: float = 6.0) -> Path:
    writer = RecordingWriter(path, metadata={"workbench.recording": {"url": "sim://"}})
    writer.add_variables([Variable("attitude_state.pitch", "float", 1, "rad"),
                          Variable("motion_targets[3]", "float"),
                          Variable("sched_stats.cycle_counter", "uint32_t")])
    writer.event("segment", 0.0, segment=0)
    cycles = np.arange(round(seconds / PERIOD))
    t = cycles * PERIOD
    pitch = np.where(t < push_s, 0.01 * np.sin(t), 1.2 * (1 - np.exp(-(t - push_s) * 3)))
    for k in range(0, len(t), 50):
        part = slice(k, k + 50)
        writer.samples("attitude_state.pitch", t[part], pitch[part])
        writer.samples("motion_targets[3]", t[part], 0.3 * np.sin(2 * t[part]))
        writer.samples("sched_stats.cycle_counter", t[part], cycles[part].astype(float))
        if t[part][0] <= push_s < t[part][-1] + PERIOD:
            writer.command("push", push_s, args={"strength_ns": 8.0})
            writer.log(2, "fallen: pitch over the limit", push_s + 0.4, None)
    writer.close()
    return path


def drawn(view, path: str) -> bool:
    x, _ = view.items[path].getData()
    return x is not None and len(x) > 0


def test_a_recording_opens_offline_with_the_live_panels_tools(qtbot, tmp_path: Path) -> None:
    rec = open_recording(fall(tmp_path / "a.mcap"))
    win = RecordingWindow(rec)
    qtbot.addWidget(win)
    win.show()
    plots = win.plots
    view = plots.views[0]
    qtbot.waitUntil(lambda: drawn(view, "attitude_state.pitch"))
    x, _y = view.items["attitude_state.pitch"].getData()
    assert x is not None and x[0] < 0.1 and x[-1] > 5.9  # the whole recording is shown
    assert plots.cursors_on
    # Cursors on the fall: values in the tree and statistics between them.
    plots.set_cursor_positions(3.5, 5.0)
    expected = rec.segments[0]["attitude_state.pitch"]
    at = float(expected.v[np.searchsorted(expected.t, 3.5, "right") - 1])
    qtbot.waitUntil(lambda: win.value_rows()["attitude_state.pitch"] == f"{at:.6g}")
    qtbot.waitUntil(lambda: "attitude_state.pitch" in plots.readout.text())
    rows = plots.readout_rows()
    pitch_row = next(row for row in rows if "attitude_state.pitch" in row)
    between = expected.v[(expected.t >= 3.5) & (expected.t <= 5.0)]
    assert pitch_row.split()[1:3] == [f"{between.min():.4g}", f"{between.max():.4g}"]
    # The log line at the cursor: the push is before it, the "fallen" line too (3.4 s).
    assert win.log_list.currentItem() is not None
    assert "fallen" in win.log_list.currentItem().text()
    assert lines_until(win.marks, 3.5) == 3  # segment event, push, log line
    # Trigger search: the next rising edge through 0.5 after the window's start.
    plots.set_cursors(False)
    plots.show_all()
    plots.trigger_channel.setCurrentText("attitude_state.pitch")
    plots.trigger_level.setValue(0.5)
    plots.trigger_button.setChecked(True)  # arming searches offline
    assert not plots.trigger_button.isChecked()
    hit = plots.last_edge
    assert hit is not None and 3.0 < hit < 3.4
    window = plots.visible_window()
    assert window is not None and window[0] <= hit <= window[1]
    assert plots.cursor_positions()[0] == hit
    assert plots.find_next_edge() is None  # no second edge: said, nothing moved
    assert "no rising edge" in plots.status.text()
    # Scrubbing: a moved window is redrawn from the recording.
    plots.show_range(1.0, 2.0)
    x, _ = view.items["attitude_state.pitch"].getData()
    assert x[0] >= 0.99 and x[-1] <= 2.01
    # An XY plot, as live.
    xy = plots.add_plot([], xy=True)
    xy.state.x_path = "motion_targets[3]"
    plots.add_to_plot(xy, ["attitude_state.pitch"])
    plots._redraw_now()
    px, _py = xy.items["attitude_state.pitch"].getData()
    assert px is not None and len(px) > 10 and np.ptp(px) > 0.1


def test_two_recordings_overlay_aligned_at_the_push(qtbot, tmp_path: Path) -> None:
    first = open_recording(fall(tmp_path / "a.mcap", push_s=3.0))
    second = open_recording(fall(tmp_path / "b.mcap", push_s=4.0, seconds=7.0))
    win = RecordingWindow(first, paths=["attitude_state.pitch"])
    qtbot.addWidget(win)
    win.show()
    assert win.common_marks(second) == ["push", "segment"]
    shift = win.overlay(second, "push")
    assert abs(shift - (-1.0)) < 1e-9
    view = win.plots.views[0]
    assert [c.path for c in view.state.curves] == ["attitude_state.pitch",
                                                   "B: attitude_state.pitch"]
    win.plots._redraw_now()
    # Both falls start at the same time on the shared axis.
    store = win.plots.store
    a = store.value_at("attitude_state.pitch", 3.5)
    b = store.value_at("B: attitude_state.pitch", 3.5)
    assert a is not None and b is not None and abs(a - b) < 1e-9
    assert "B: sched_stats.cycle_counter" in win.value_rows()
    assert sum("fallen" in m.text for m in win.marks) == 2


def test_a_dropped_recording_opens_in_the_window(qtbot, window, tmp_path: Path) -> None:
    path = fall(tmp_path / "dropped.mcap")
    mime = QMimeData()
    mime.setUrls([QUrl.fromLocalFile(str(path))])
    pos = QPointF(window.rect().center())
    buttons, keys = Qt.MouseButton.NoButton, Qt.KeyboardModifier.NoModifier
    # Qt delivers a drop only to the widget a real drag entered: the window's filter is
    # handed the events here, as Qt hands them to it.
    filter_ = window.recording.drops
    enter = QDragEnterEvent(pos, Qt.DropAction.CopyAction, mime, buttons, keys)
    assert filter_.eventFilter(window, enter) and enter.isAccepted()
    other = QMimeData()
    other.setUrls([QUrl.fromLocalFile(str(tmp_path / "notes.txt"))])
    ignored = QDragEnterEvent(pos, Qt.DropAction.CopyAction, other, buttons, keys)
    ignored.ignore()
    assert not filter_.eventFilter(window, ignored) and not ignored.isAccepted()
    event = QDropEvent(pos, Qt.DropAction.CopyAction, mime, buttons, keys)
    assert filter_.eventFilter(window, event)
    assert window.acceptDrops()
    assert len(window.recording.views) == 1
    opened = window.recording.views[0]
    assert opened.recording.path == path and opened.plots.views
    assert window.recording.open(tmp_path / "missing.mcap") is None
    assert "not opened" in window.statusBar().currentMessage()


def test_workbench_gui_opens_a_recording_file(tmp_path: Path) -> None:
    path = fall(tmp_path / "cli.mcap")
    shot = tmp_path / "shot.png"
    result = subprocess.run([sys.executable, "-m", "workbench.cli", "gui", str(path),
                             "--screenshot", str(shot), "--quit-after", "1.5"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert shot.stat().st_size > 10_000
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(b"not an mcap file at all")
    result = subprocess.run([sys.executable, "-m", "workbench.cli", "gui", str(bad)],
                            capture_output=True, text=True, timeout=60)
    assert result.returncode == 2 and "not an MCAP file" in result.stderr
