"""The Tuning tab's runs in a running recording, on ``sim://``: a live push joins the file as
channels of its own on the recording's time base (the same samples the plots recorded at the
same cycles), its push a command at the cycle it landed; a headless push and an auto-tune's
evaluations are saved as recordings beside the file and noted in it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from gui_helpers import wait_connected
from PySide6.QtCore import Qt

from workbench.model.link_worker import LinkSettings
from workbench.record import open_recording

GYRO = "robot_gyro_rad_s[0]"


def test_tuning_runs_are_recorded_while_the_record_button_is_on(qtbot, window, sim_url,
                                                                 tmp_path: Path) -> None:
    control, panel = window.recording, window.tuning
    control.directory = tmp_path
    assert control.runs_action.isChecked()  # the default: runs are recorded
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    window.plots.set_history(120)
    window.plots.add_plot([GYRO])
    qtbot.waitUntil(lambda: window.plots.store.count(GYRO) > 20, timeout=15000)
    qtbot.waitUntil(lambda: "balance.ankle_pitch.kp" in panel.rows, timeout=10_000)
    control.action.trigger()
    assert control.recording
    qtbot.waitUntil(lambda: control.recorder.samples > 50, timeout=15000)

    panel.push_impulse.setValue(1.0)
    panel.push_at.setValue(0.3)
    qtbot.mouseClick(panel.run_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: panel.table.rowCount() == 1, timeout=30_000)
    live = panel.runs[0]
    assert "recorded as run1/" in window.statusBar().currentMessage()

    panel.push_live.setChecked(False)  # a fresh robot in a child process
    qtbot.mouseClick(panel.run_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: panel.table.rowCount() == 2, timeout=90_000)
    assert "ran headless: saved to" in window.statusBar().currentMessage()

    panel.budget.setValue(1)
    qtbot.mouseClick(panel.tune_button, Qt.MouseButton.LeftButton)
    folder = Path(panel.job.job["record_dir"])
    assert folder.parent == control.recorder.runs_dir
    qtbot.waitUntil(lambda: any(folder.glob("*.mcap")), timeout=120_000)
    panel.cancel_job()
    control.action.trigger()
    qtbot.waitUntil(lambda: control._closing is None, timeout=30_000)

    rec = open_recording(control.last_path)
    assert rec.complete and len(rec.segments) == 1
    start = live.summary["start_s"]
    for channel, values in live.channels.items():
        t, v = rec.column(f"run1/{channel}", 0)
        np.testing.assert_allclose(t, start + live.t, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(v, values)
    # The same time base: where the run and the plots sampled the gyro at the same cycle,
    # they read the same value.
    t_run, v_run = rec.column(f"run1/{GYRO}", 0)
    t_plot, v_plot = rec.column(GYRO, 0)
    common, i_run, i_plot = np.intersect1d(np.round(t_run, 6), np.round(t_plot, 6),
                                           return_indices=True)
    assert len(common) > 0.8 * len(t_run)
    np.testing.assert_array_equal(v_run[i_run], v_plot[i_plot])
    push = next(c for c in rec.commands if c.kind == "push" and c.fields["args"].get("run") == 1)
    # At the cycle it landed (a cycle is 10 ms; the two sums round differently in the last bit).
    assert abs(push.target_s - (start + live.event_s)) < 1e-6

    saved = next(e for e in rec.events if e.kind == "run_saved")
    headless = open_recording(saved.fields["file"])
    np.testing.assert_array_equal(headless.column("truth.tilt_deg", 0)[1],
                                  panel.runs[1].channels["truth.tilt_deg"])
    tuned = next(e for e in rec.events if e.kind == "autotune")
    assert Path(tuned.fields["folder"]) == folder
