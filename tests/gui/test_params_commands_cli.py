"""Parameters table, command bar and the ``workbench gui --screenshot`` start-up path."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

from gui_helpers import ask, wait_connected
from PySide6.QtCore import Qt
from PySide6.QtGui import QImage

from firmware_bridge.codec import Frame
from firmware_bridge.protocol import Command, LogLevel
from workbench.gui.params_dock import VALUE
from workbench.model.frame_tap import describe_frame
from workbench.model.link_worker import LinkSettings
from workbench.model.log_buffer import KIND_FRAME, LogBuffer, LogFilter

REPO = Path(__file__).resolve().parents[2]


def target_value(qtbot, win, name: str) -> Any:
    return ask(qtbot, win, win.connection.get_param, name)


def test_parameter_table_groups_sets_and_refuses(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    params = window.params
    qtbot.waitUntil(lambda: params.row_of("core.led_blink_ms") is not None, timeout=5000)
    groups = [params.table.topLevelItem(i).text(0)
              for i in range(params.table.topLevelItemCount())]
    assert "core" in groups
    row = params.row_of("core.led_blink_ms")
    assert row.text(3) == "ms" and row.text(4) == "20" and row.text(5) == "5000"

    row.setText(VALUE, "10")  # below the minimum of 20: the firmware refuses
    qtbot.waitUntil(lambda: row.text(VALUE) == "500", timeout=5000)
    assert target_value(qtbot, window, "core.led_blink_ms") == 500
    row.setText(VALUE, "often")
    assert row.text(VALUE) == "500"

    row.setText(VALUE, "750")
    qtbot.waitUntil(lambda: target_value(qtbot, window, "core.led_blink_ms") == 750,
                    timeout=5000)

    defaults = next(b for b in window.params.action_buttons if b.text() == "Defaults")
    qtbot.mouseClick(defaults, Qt.MouseButton.LeftButton)
    qtbot.waitUntil(lambda: target_value(qtbot, window, "core.led_blink_ms") == 500,
                    timeout=5000)

    def shown() -> str | None:  # the row as the table now holds it (Defaults reads it again)
        current = params.row_of("core.led_blink_ms")
        return None if current is None else current.text(VALUE)

    qtbot.waitUntil(lambda: shown() == "500", timeout=5000)  # it showed 750 before
    # The storage commands live on the Parameters tab, not in the command strip.
    assert "Load from storage" not in window.commands.buttons
    assert "Load from target" in {b.text() for b in window.params.action_buttons}


def test_log_filter_and_frame_description() -> None:
    buffer = LogBuffer(capacity=10)
    buffer.append("firmware", LogLevel.DEBUG, "debug detail")
    buffer.append("firmware", LogLevel.ERROR, "bad thing")
    buffer.append(KIND_FRAME, LogLevel.DEBUG, describe_frame("tx", Frame(Command.HELLO, 3, b"")))
    shown = [e.text for e in buffer.entries() if LogFilter(LogLevel.INFO).accepts(e)]
    assert shown == ["bad thing"]
    debug = [e.text for e in buffer.entries() if LogFilter(LogLevel.DEBUG).accepts(e)]
    assert debug[2].split() == ["PC", "→", "FW", "HELLO", "seq=3", "len=0"]
    no_frames = LogFilter(LogLevel.DEBUG, show_frames=False)
    assert [e.text for e in buffer.entries() if no_frames.accepts(e)] == debug[:2]
    reply = describe_frame("rx", Frame(Command.READ_MEM | 0x80, 9, bytes([3, 4])))
    # In columns: direction, command, sequence, length, status, then the decoded data.
    assert reply == ("FW → PC READ_MEM reply         seq=9    len=2     "
                     "reqseq=3 status=OUT_OF_RANGE [03 04]")
    assert buffer.since(2)[0].kind == KIND_FRAME and buffer.since(99) == []


def test_cli_opens_the_window_on_sim_and_saves_a_screenshot(tmp_path: Path) -> None:
    shot = tmp_path / "window.png"
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    storage = tmp_path / "sim.bin"
    result = subprocess.run(
        [sys.executable, "-m", "workbench.cli", "gui", f"sim://?storage={storage}",
         "--watch", "sched_stats.cycle_counter", "--screenshot", str(shot),
         "--quit-after", "2"],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    image = QImage(str(shot))
    # The window opens no larger than the screen (offscreen: 800×800, less the frame).
    assert image.width() >= 780 and image.height() >= 500

    refused = subprocess.run(
        [sys.executable, "-m", "workbench.cli", "gui", "--screenshot", str(shot)],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=60)
    assert refused.returncode == 1 and "needs --quit-after" in refused.stderr


def test_connect_dialog_builds_settings_and_refuses_a_bad_baud_rate(qtbot) -> None:
    import pytest

    from workbench.gui.connect_dialog import ConnectDialog, RecentFiles

    recent = RecentFiles()
    recent.add("elf", "/tmp/a.elf")
    dialog = ConnectDialog(recent, LinkSettings("socket://127.0.0.1:9", "/tmp/a.elf"))
    qtbot.addWidget(dialog)
    assert dialog.url_button.isChecked()
    assert dialog.elf_box.findText("/tmp/a.elf") >= 0
    settings = dialog.settings()
    assert (settings.url, settings.elf, settings.map_path) == (
        "socket://127.0.0.1:9", "/tmp/a.elf", None)
    dialog.serial_button.setChecked(True)
    dialog.port_box.setEditText("/dev/ttyUSB7")
    dialog.baud_box.setCurrentText("115200")
    assert (dialog.settings().url, dialog.settings().baudrate) == ("/dev/ttyUSB7", 115200)
    dialog.baud_box.setCurrentText("fast")
    with pytest.raises(ValueError, match="baud rate"):
        dialog.settings()
    dialog.sim_button.setChecked(True)
    dialog.baud_box.setCurrentText("1000000")
    assert dialog.settings().url == "sim://"
