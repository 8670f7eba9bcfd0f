"""The window's Record button on ``sim://``: what the plots received while the robot walked
and was pushed, reopened by the headless reader and offline in the window; a full disk.

The plots keep two minutes of history, so everything recorded is still in their rings to be
compared with; the watch list's reads, the commands sent and the firmware log go in too.
"""

from __future__ import annotations

import errno
from pathlib import Path

import numpy as np
from gui_helpers import ask, wait_connected

from workbench.model import recorder as recorder_module
from workbench.model.commands import PushSpec
from workbench.model.link_worker import LinkSettings
from workbench.record import open_recording
from workbench.record import writer as writer_module

PATHS = ["sched_stats.cycle_counter", "motion_targets[3]", "attitude_state.pitch"]


def start_plots(qtbot, window, sim_url: str, tmp_path: Path) -> None:
    window.recording.directory = tmp_path
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    window.plots.set_history(120)
    window.plots.add_plot(PATHS)
    qtbot.waitUntil(lambda: window.plots.store.count(PATHS[0]) > 20, timeout=15000)


def test_the_record_button_records_what_the_plots_receive(qtbot, window, sim_url,
                                                          tmp_path: Path) -> None:
    start_plots(qtbot, window, sim_url, tmp_path)
    window.watch.model.add_paths(["fw_led_on"])
    control = window.recording
    store = window.plots.store
    control.action.trigger()
    assert control.recording and control.action.isChecked()
    before = {p: store.total(p) for p in PATHS}
    qtbot.waitUntil(lambda: control.status.text().startswith("● REC 00:0"), timeout=5000)
    assert control.status.isVisible()
    ask(qtbot, window, window.connection.walk, 0.15, 0.0, 0.0)
    qtbot.waitUntil(lambda: control.recorder.samples > 900, timeout=40000)
    ask(qtbot, window, window.connection.push, PushSpec(0.0, 2.0, 0.1))
    qtbot.waitUntil(lambda: control.recorder.samples > 1800, timeout=40000)
    qtbot.waitUntil(lambda: " kB" in control.status.text() or " MB" in control.status.text(),
                    timeout=5000)
    at_stop = {p: store.total(p) for p in PATHS}
    control.action.trigger()
    assert not control.recording
    qtbot.waitUntil(lambda: control._closing is None, timeout=20000)
    assert not control.status.isVisible() and control.last_error is None
    path = control.last_path
    assert path is not None and path.parent == tmp_path
    assert "recorded" in window.statusBar().currentMessage()

    rec = open_recording(path)
    assert rec.complete and len(rec.segments) == 1
    for p in PATHS:
        t_live, v_live = store.view(p)
        skip = before[p] - (store.total(p) - store.count(p))
        t, v = rec.column(p, 0)
        np.testing.assert_array_equal(v, v_live[skip:skip + len(v)])
        np.testing.assert_allclose(t, t_live[skip:skip + len(t)], rtol=0, atol=1e-9)
        assert len(t) >= at_stop[p] - before[p]
    assert np.ptp(rec.column(PATHS[1], 0)[1]) > 0, "the robot walked"
    sent = [c.kind for c in rec.commands if c.kind in ("walk", "push")]
    assert sent == ["walk", "push"]
    assert rec.variables["fw_led_on"].divider == 0 and len(rec.column("fw_led_on", 0)[0]) > 1
    assert rec.metadata["workbench.recording"]["url"] == sim_url
    assert "core.log_level" in rec.parameters

    # Offline in the window: the same samples in the plots, values at the cursor.
    view = control.open(path)
    assert view is not None
    qtbot.addWidget(view)
    t, v = rec.column(PATHS[2], 0)
    middle = float(t[len(t) // 2])
    view.plots.set_cursor_positions(middle, float(t[-1]))
    expected = v[np.searchsorted(t, middle, "right") - 1]
    qtbot.waitUntil(lambda: view.value_rows()[PATHS[2]] == f"{expected:.6g}", timeout=5000)
    assert view.plots.store.count(PATHS[2]) == len(t)


def test_a_full_disk_ends_the_recording_with_a_message(qtbot, window, sim_url, tmp_path: Path,
                                                       monkeypatch) -> None:
    class Small(writer_module._File):
        def _write(self, view: memoryview) -> int:
            if self.offset + len(view) > 40_000:
                raise OSError(errno.ENOSPC, "No space left on device")
            return super()._write(view)

    real = recorder_module.RecordingWriter
    monkeypatch.setattr(recorder_module, "RecordingWriter",
                        lambda path, **kw: real(path, opener=Small, flush_s=0.05, **kw))
    start_plots(qtbot, window, sim_url, tmp_path)
    control = window.recording
    control.action.trigger()
    qtbot.waitUntil(lambda: not control.recording and control._closing is None,
                    timeout=60000)
    assert not control.action.isChecked()
    assert "No space left on device" in control.status.text() and control.status.isVisible()
    assert any("recording stopped" in w for w in window.warnings)
    rec = open_recording(control.last_path)
    assert len(rec.column(PATHS[0], 0)[0]) > 0  # what reached the disk reads
