"""The tuning panel in the window, through sim://: edits reach the firmware, links hold."""

from __future__ import annotations

import os
import sys
import tempfile
import urllib.parse
from pathlib import Path
from typing import Any

import pytest

os.environ["QT_QPA_PLATFORM"] = "offscreen"
_PRIVATE = Path(tempfile.mkdtemp(prefix="workbench-tuning-tests-"))
for _name in ("XDG_CONFIG_HOME", "XDG_STATE_HOME", "XDG_CACHE_HOME", "XDG_DATA_HOME"):
    os.environ[_name] = str(_PRIVATE / _name.lower())
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "gui"))

from gui_helpers import wait_connected  # noqa: E402

from workbench.gui.main_window import MainWindow  # noqa: E402
from workbench.model.link_worker import LinkSettings  # noqa: E402


def target_value(qtbot, win, name: str) -> Any:
    box: dict[str, Any] = {}
    win.bridge.run(lambda info, target: target.param_get(name),
                   lambda result, error: box.update(result=result, error=error))
    qtbot.waitUntil(lambda: "result" in box, timeout=5000)
    assert box["error"] is None
    return box["result"]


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
