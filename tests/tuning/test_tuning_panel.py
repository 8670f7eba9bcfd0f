"""The tuning panel in the window, through sim://: edits reach the firmware, links hold, live
steps and pushes run on the connected robot, and the compare view shows what differs."""

from __future__ import annotations

import os
import sys
import tempfile
import urllib.parse
from pathlib import Path
from typing import Any

import pytest
from PySide6.QtCore import Qt

os.environ["QT_QPA_PLATFORM"] = "offscreen"
_PRIVATE = Path(tempfile.mkdtemp(prefix="workbench-tuning-tests-"))
for _name in ("XDG_CONFIG_HOME", "XDG_STATE_HOME", "XDG_CACHE_HOME", "XDG_DATA_HOME"):
    os.environ[_name] = str(_PRIVATE / _name.lower())
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "gui"))

from gui_helpers import ask, wait_connected  # noqa: E402

from workbench.gui.main_window import MainWindow  # noqa: E402
from workbench.model.link_worker import LinkSettings  # noqa: E402
from workbench.tuning.gainsets import GainSetStore  # noqa: E402


def target_value(qtbot, win, name: str) -> Any:
    return ask(qtbot, win, win.connection.get_param, name)


@pytest.fixture
def window(qtbot, tmp_path):
    win = MainWindow(retry_interval=0.3)
    qtbot.addWidget(win)
    win.show()
    url = "sim://?" + urllib.parse.urlencode({"storage": str(tmp_path / "params.bin")})
    win.connect_to(LinkSettings(url))
    wait_connected(qtbot, win)
    yield win
    win.shutdown()


def test_panel_edits_reach_the_firmware_and_links_move_together(qtbot, window) -> None:
    panel = window.tuning
    qtbot.waitUntil(lambda: "balance.ankle_pitch.kp" in panel.rows, timeout=10_000)
    assert "balance.ankle_roll.kp" in panel.rows
    row = panel.rows["balance.ankle_pitch.kp"]
    assert row.spin.minimum() == -2.0 and row.spin.maximum() == 2.0  # registered range
    row.spin.setValue(0.1234)
    qtbot.waitUntil(lambda: abs(target_value(qtbot, window, "balance.ankle_pitch.kp")
                                - 0.1234) < 1e-6, timeout=5000)
    roll_before = target_value(qtbot, window, "balance.ankle_roll.kp")
    assert abs(roll_before - 0.1234) > 1e-3  # not linked yet

    panel.link_boxes[("balance.ankle_pitch", "balance.ankle_roll")].setChecked(True)
    row.slider.setValue(600)  # 20 % above the middle of -2..2: 0.4
    qtbot.waitUntil(lambda: abs(target_value(qtbot, window, "balance.ankle_roll.kp")
                                - 0.4) < 1e-6, timeout=5000)
    assert abs(target_value(qtbot, window, "balance.ankle_pitch.kp") - 0.4) < 1e-6
    assert abs(panel.rows["balance.ankle_roll.kp"].spin.value() - 0.4) < 1e-6

    panel.undo()  # one step: both gains back
    qtbot.waitUntil(lambda: abs(target_value(qtbot, window, "balance.ankle_roll.kp")
                                - roll_before) < 1e-6, timeout=5000)
    assert abs(target_value(qtbot, window, "balance.ankle_pitch.kp") - 0.1234) < 1e-6


def test_dock_runs_a_live_step_and_a_live_push_on_the_connected_sim(qtbot, window) -> None:
    panel = window.tuning
    qtbot.waitUntil(lambda: "balance.ankle_pitch.kp" in panel.rows, timeout=10_000)
    panel.step_variable.setEditText("robot_joints[3].offset_units")
    panel.step_amplitude.setValue(10.0)
    panel.step_duration.setValue(0.3)
    panel.step_seconds.setValue(1.2)
    qtbot.mouseClick(panel.step_button, Qt.MouseButton.LeftButton)
    assert panel.live_token is not None  # running off the GUI thread, the GUI goes on
    # ... and off the link worker: a read through the window's link is served meanwhile,
    # well before the 1.2 s recording is over.
    assert target_value_of(qtbot, window, "sched_stats.cycle_counter") > 0
    assert panel.live_token is not None and panel.table.rowCount() == 0
    qtbot.waitUntil(lambda: panel.table.rowCount() == 1, timeout=20_000)
    run = panel.runs[0]
    assert run.summary["target_mode"] == "stream" and run.summary["lost_samples"] == 0
    assert panel.plot_channel.currentText() == "truth.tilt_deg"  # the body's truth came along
    panel.plot_channel.setCurrentText("robot_joints[3].offset_units")
    assert panel.table.item(0, 4).text() == "robot_joints[3].offset_units"
    assert panel.table.item(0, 5).text() == "10"  # the pulse's peak, as recorded
    assert target_value_of(qtbot, window, "robot_joints[3].offset_units") == 0  # restored

    panel.push_impulse.setValue(1.0)  # N·s: 10 N over the push's 0.1 s
    panel.push_at.setValue(0.3)
    assert panel.push_live.isChecked()
    qtbot.mouseClick(panel.run_button, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: panel.table.rowCount() == 2, timeout=20_000)
    push = panel.runs[1]
    assert push.event_s == pytest.approx(0.3, abs=1e-9) and not push.fell
    assert panel.plot_channel.currentText() == "truth.tilt_deg"
    assert panel.table.item(1, 2).text() == "no"
    assert len(panel.plot.getPlotItem().listDataItems()) == 2  # both runs overlaid


def target_value_of(qtbot, win, path: str) -> Any:
    return ask(qtbot, win, win.connection.read_path, path)


def test_compare_view_highlights_what_differs(qtbot, window, tmp_path) -> None:
    panel = window.tuning
    panel.store = GainSetStore(tmp_path / "sets")
    qtbot.waitUntil(lambda: "balance.ankle_pitch.kp" in panel.rows, timeout=10_000)
    panel.save_set("before")
    panel.rows["balance.hip_pitch.kp"].spin.setValue(0.2468)
    qtbot.waitUntil(lambda: abs(target_value(qtbot, window, "balance.hip_pitch.kp")
                                - 0.2468) < 1e-6, timeout=5000)
    panel.save_set("after")
    panel.rows["balance.ankle_roll.kd"].spin.setValue(0.0135)  # only on the target
    qtbot.waitUntil(lambda: abs(target_value(qtbot, window, "balance.ankle_roll.kd")
                                - 0.0135) < 1e-6, timeout=5000)
    dialog = panel.open_compare()
    dialog.check(["before", "after"])
    assert dialog.table.columnCount() == 3  # before, after, target now
    assert sorted(dialog.highlighted()) == ["balance.ankle_roll.kd", "balance.hip_pitch.kp"]
    dialog.with_current.setChecked(False)
    assert dialog.highlighted() == ["balance.hip_pitch.kp"]
    dialog.only_differences.setChecked(True)
    assert dialog.table.rowCount() == 1
    dialog.close()
