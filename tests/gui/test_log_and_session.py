"""The protocol log's level (shown and set on the firmware) and the session file round trip."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from gui_helpers import ask, wait_connected
from PySide6.QtCore import Qt

from firmware_bridge.protocol import LogLevel
from workbench.gui.main_window import MainWindow
from workbench.model import session_file
from workbench.model.link_worker import LinkSettings
from workbench.model.log_buffer import KIND_FIRMWARE

CHANGED = "param core.led_blink_ms changed"


def firmware_lines(win) -> list[str]:
    return [e.text for e in win.log.entries() if e.kind == KIND_FIRMWARE]


def level_event(win, name: str) -> bool:
    return any(e.text == f"firmware log level set to {name}" for e in win.log.entries())


def test_level_filters_the_view_and_sets_the_firmware_level(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    panel = window.log_panel
    qtbot.waitUntil(lambda: level_event(window, "info"), timeout=5000)
    qtbot.waitUntil(lambda: any("firmware started" in line for line in panel.shown_lines()),
                    timeout=5000)

    panel.level_box.setCurrentIndex(panel.level_box.findData(LogLevel.DEBUG))
    qtbot.waitUntil(lambda: level_event(window, "debug"), timeout=5000)
    ask(qtbot, window, window.connection.set_param, "core.led_blink_ms", 321)
    qtbot.waitUntil(lambda: any(CHANGED in line for line in panel.shown_lines()), timeout=5000)

    # Back to info: the firmware itself stops sending debug messages.
    panel.level_box.setCurrentIndex(panel.level_box.findData(LogLevel.INFO))
    qtbot.waitUntil(lambda: level_event(window, "info") and sum(
        e.text == "firmware log level set to info" for e in window.log.entries()) == 2,
        timeout=5000)
    assert not any(CHANGED in line for line in panel.shown_lines())  # hidden in the view
    sent_before = firmware_lines(window).count(CHANGED)
    ask(qtbot, window, window.connection.set_param, "core.led_blink_ms", 456)
    cycle = ask(qtbot, window, window.connection.status).cycle_counter
    # Wait (on a condition) until the firmware has run well past the change.
    qtbot.waitUntil(lambda: ask(qtbot, window, window.connection.status).cycle_counter > cycle + 5,
                    timeout=5000)
    assert firmware_lines(window).count(CHANGED) == sent_before  # none sent at info

    panel.level_box.setCurrentIndex(panel.level_box.findData(LogLevel.WARNING))
    assert not any("firmware started" in line for line in panel.shown_lines())
    assert any("firmware started" in line for line in firmware_lines(window))  # kept

    panel.text_box.setText("started")
    panel.level_box.setCurrentIndex(panel.level_box.findData(LogLevel.INFO))
    lines = panel.shown_lines()
    assert lines and all("started" in line for line in lines)


def test_log_memory_is_bounded(qtbot) -> None:
    win = MainWindow(log_capacity=50)
    qtbot.addWidget(win)
    try:
        for i in range(500):
            win.log.append("workbench", LogLevel.INFO, f"line {i}")
        assert len(win.log) == 50
        assert win.log.dropped == 450
        win.log_panel.pull()
        lines = win.log_panel.shown_lines()
        assert lines[-1].endswith("line 499") and len(lines) <= 50
    finally:
        win.shutdown()


def test_session_round_trip(qtbot, sim_url, tmp_path: Path) -> None:
    path = tmp_path / "bench.json"
    first = MainWindow()
    qtbot.addWidget(first)
    first.show()
    try:
        first.connect_to(LinkSettings(sim_url))
        wait_connected(qtbot, first)
        first.watch.model.add_paths(["sched_stats.overruns", "fw_led_blink_ms"])
        entry = first.watch.model.watch.entries[1]
        entry.fmt, entry.scale, entry.offset, entry.unit = "hex", 2.0, 1.0, "ms"
        first.watch.set_rate(12.0)
        first.log_panel.set_level(LogLevel.WARNING)
        first.addDockWidget(Qt.DockWidgetArea.LeftDockWidgetArea, first.docks["log"])
        first.docks["tree"].close()
        assert first.save_session(path)
    finally:
        first.shutdown()

    saved = json.loads(path.read_text())
    assert saved["url"] == sim_url and saved["watch"][1]["format"] == "hex"

    second = MainWindow()
    qtbot.addWidget(second)
    second.show()
    try:
        assert second.open_session(path)
        wait_connected(qtbot, second)
        entries = second.watch.model.watch.entries
        assert [e.path for e in entries] == ["sched_stats.overruns", "fw_led_blink_ms"]
        assert (entries[1].fmt, entries[1].scale, entries[1].offset, entries[1].unit) == (
            "hex", 2.0, 1.0, "ms")
        assert second.watch.rate == 12.0
        assert second.log_panel.level is LogLevel.WARNING
        assert second.dockWidgetArea(second.docks["log"]) == Qt.DockWidgetArea.LeftDockWidgetArea
        assert not second.docks["tree"].isVisible()
        assert second.link_settings is not None and second.link_settings.url == sim_url
        qtbot.waitUntil(lambda: entries[0].value is not None and entries[1].value is not None,
                        timeout=5000)
    finally:
        second.shutdown()


@pytest.mark.parametrize("content, message", [
    ("not json", "not valid JSON"),
    ('{"format": "something-else"}', "not a workbench session"),
    ('{"format": "firmware-workbench-session", "version": 1, "watch": [{"path": ""}]}',
     "non-empty 'path'"),
    ('{"format": "firmware-workbench-session", "version": 99}', "not supported"),
])
def test_bad_session_files_are_refused_in_the_window(qtbot, window, tmp_path: Path,
                                                      content: str, message: str) -> None:
    path = tmp_path / "bad.json"
    path.write_text(content)
    with pytest.raises(session_file.SessionError, match=message):
        session_file.load(path)
    window.watch.model.add_paths(["kept.path"])
    assert not window.open_session(path)
    assert message in window.warning_label.text()
    assert [e.path for e in window.watch.model.watch.entries] == ["kept.path"]  # nothing lost
