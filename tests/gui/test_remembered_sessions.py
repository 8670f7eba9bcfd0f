"""What the window remembers: the last session comes back on a plain launch (``--fresh`` and
File › Start a fresh session are the ways out), the recent ELF files and sessions menus open
what they list, and a ``--session`` file that does not exist is an error."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from gui_helpers import wait_connected

from workbench.gui.app import GuiOptions, start
from workbench.gui.main_window import MainWindow
from workbench.model.link_worker import LinkSettings

REPO = Path(__file__).resolve().parents[2]


def new_window(qtbot) -> MainWindow:
    win = MainWindow(retry_interval=0.3)
    qtbot.addWidget(win)
    win.show()
    return win


def menu_actions(menu) -> list:
    menu.aboutToShow.emit()  # the menu fills itself when it opens
    return [a for a in menu.actions() if a.isEnabled()]


def test_a_plain_launch_restores_the_last_session_unless_fresh(qtbot, sim_url) -> None:
    first = new_window(qtbot)
    try:
        first.connect_to(LinkSettings(sim_url))
        wait_connected(qtbot, first)
        first.watch.model.add_paths(["fw_led_blink_ms"])
        first.plots.add_plot(["sched_stats.cycle_counter"])
    finally:
        first.close()  # closing saves the last session
    again = new_window(qtbot)
    try:
        start(again, GuiOptions())
        wait_connected(qtbot, again)
        assert again.link_settings.url == sim_url
        assert [e.path for e in again.watch.model.watch.entries] == ["fw_led_blink_ms"]
        assert [c.path for c in again.plots.state.plots[0].curves] \
            == ["sched_stats.cycle_counter"]
        again.fresh_action.trigger()
        assert again.watch.model.watch.entries == [] and again.plots.state.plots == []
    finally:
        again.shutdown()
    fresh = new_window(qtbot)
    try:
        start(fresh, GuiOptions(url=sim_url, restore_last=False))
        assert fresh.watch.model.watch.entries == [] and fresh.plots.state.plots == []
    finally:
        fresh.shutdown()


def test_recent_elf_files_and_sessions_open_what_they_list(qtbot, window, sim_url,
                                                          tmp_path: Path) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    elf = window.bridge.info.elf_path
    assert elf
    listed = menu_actions(window.recent_menu)
    assert [a.text() for a in listed][:1] == [elf]
    window.watch.model.add_paths(["fw_led_blink_ms"])
    saved = tmp_path / "tuning.json"
    assert window.save_session(saved)
    window.watch.model.restore([])
    sessions = menu_actions(window.recent_sessions_menu)
    assert sessions[0].text() == str(saved.resolve())
    sessions[0].trigger()
    assert [e.path for e in window.watch.model.watch.entries] == ["fw_led_blink_ms"]
    wait_connected(qtbot, window)
    listed[0].trigger()  # the same target, with that ELF
    qtbot.waitUntil(lambda: window.link_settings.elf == elf, timeout=5000)
    wait_connected(qtbot, window)
    assert window.bridge.info.elf_path == elf


def test_a_missing_session_file_is_an_error(tmp_path: Path) -> None:
    missing = tmp_path / "no-such-session.json"
    env = dict(os.environ, QT_QPA_PLATFORM="offscreen")
    result = subprocess.run(
        [sys.executable, "-m", "workbench.cli", "gui", "--session", str(missing)],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=60)
    assert result.returncode == 1
    assert f"session file {missing} does not exist" in result.stderr
    version = subprocess.run([sys.executable, "-m", "workbench.cli", "--version"],
                             cwd=REPO, env=env, capture_output=True, text=True, timeout=60)
    assert version.returncode == 0 and version.stdout.strip() == "workbench 0.1.0"
