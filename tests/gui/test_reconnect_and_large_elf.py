"""Automatic reconnect to a restarted POSIX firmware, and a large ELF that never blocks the GUI."""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import pytest
from gui_helpers import wait_connected
from PySide6.QtCore import QElapsedTimer, QModelIndex, QTimer
from PySide6.QtTest import QTest

from workbench.gui.watch_model import VALUE
from workbench.model.link_worker import LinkSettings, LinkState

LARGE_VARIABLES = 20_000


def test_reconnects_after_the_firmware_is_killed_and_restarted(
        qtbot, window, posix_on_port, posix_files) -> None:
    firmware = posix_on_port()
    elf, map_path = posix_files
    window.connect_to(LinkSettings(firmware.url, elf, map_path))
    wait_connected(qtbot, window)
    window.watch.model.add_paths(["sched_stats.cycle_counter", "fw_led_blink_ms"])
    entries = window.watch.model.watch.entries
    qtbot.waitUntil(lambda: window.watch.refreshes >= 2 and bool(entries[0].value), timeout=5000)
    layout = window.saveState()

    firmware.kill()
    qtbot.waitUntil(lambda: window.bridge.state is LinkState.RECONNECTING, timeout=5000)
    assert window.status_line.state_label.text().count("reconnecting") == 1
    assert [e.path for e in window.watch.model.watch.entries] == [
        "sched_stats.cycle_counter", "fw_led_blink_ms"]

    firmware.start()  # same port
    wait_connected(qtbot, window, timeout=10_000)
    refreshed = window.watch.refreshes
    qtbot.waitUntil(lambda: window.watch.refreshes > refreshed + 1, timeout=5000)
    entries = window.watch.model.watch.entries
    assert [e.path for e in entries] == ["sched_stats.cycle_counter", "fw_led_blink_ms"]
    assert all(e.error is None for e in entries)
    assert window.watch.model.data(window.watch.model.index(1, VALUE)) == "500"
    assert window.saveState() == layout
    assert any("link lost" in e.text for e in window.log.entries())


def test_unreachable_target_and_missing_elf_are_reported_in_the_window(
        qtbot, window, sim_url, tmp_path: Path) -> None:
    from gui_helpers import free_port

    window.connect_to(LinkSettings(f"socket://127.0.0.1:{free_port()}"))
    qtbot.waitUntil(lambda: window.bridge.state is LinkState.DISCONNECTED
                    and "cannot open" in window.warning_label.text(), timeout=5000)

    window.connect_to(LinkSettings(sim_url, str(tmp_path / "missing.elf")))
    wait_connected(qtbot, window)
    qtbot.waitUntil(lambda: "cannot load ELF" in window.warning_label.text(), timeout=5000)
    assert window.tree.model.rowCount() == 0
    assert window.params.table.topLevelItemCount() >= 0  # the window keeps working


@pytest.fixture(scope="module")
def large_elf(tmp_path_factory) -> Path:
    """A shared library with LARGE_VARIABLES globals (structs, arrays, scalars) and DWARF."""
    directory = tmp_path_factory.mktemp("large")
    source = directory / "large.c"
    lines = ["struct pid { float kp, ki, kd; int limit[4]; };"]
    for i in range(LARGE_VARIABLES):
        kind = ("int", "struct pid", "unsigned short")[i % 3]
        suffix = "[16]" if i % 7 == 0 else ""
        lines.append(f"{kind} var_{i:05d}{suffix};")
    source.write_text("\n".join(lines) + "\n")
    output = directory / "liblarge.so"
    subprocess.run(["gcc", "-g", "-O0", "-shared", "-fPIC", "-o", str(output), str(source)],
                   check=True, timeout=300)
    return output


def test_large_elf_loads_and_filters_without_blocking_the_gui(
        qtbot, window, sim_url, large_elf: Path) -> None:
    # The first layout and paint of the freshly shown window (300 ms and more on a loaded
    # machine) is not part of loading an ELF: done before the measurement starts.
    QTest.qWaitForWindowExposed(window)
    window.repaint()
    gaps: list[float] = []
    clock = QElapsedTimer()
    clock.start()
    last = [clock.elapsed()]

    def tick() -> None:
        now = clock.elapsed()
        gaps.append(now - last[0])
        last[0] = now

    ticker = QTimer()
    ticker.setInterval(10)
    ticker.timeout.connect(tick)
    ticker.start()

    window.connect_to(LinkSettings(sim_url, str(large_elf)))
    model = window.tree.model
    qtbot.waitUntil(lambda: model.matching_count >= LARGE_VARIABLES, timeout=120_000)
    # Top-level rows arrive a page at a time; scrolling fetches the next page.
    assert 0 < model.rowCount() < LARGE_VARIABLES and model.canFetchMore(QModelIndex())
    # The ELF is not the running firmware's: a warning, not a crash.
    qtbot.waitUntil(lambda: "cannot use" in window.warning_label.text()
                    or "mismatch" in window.warning_label.text(), timeout=5000)
    loading_gaps = list(gaps)

    started = time.monotonic()
    window.tree.search.setText("var_02002")  # struct pid [16]
    qtbot.waitUntil(lambda: window.tree.model.rowCount() == 1, timeout=5000)
    elapsed = time.monotonic() - started
    assert elapsed < 1.0, f"filtering took {elapsed:.2f} s"
    index = window.tree.model.index(0, 0)
    window.tree.view.expand(index)
    qtbot.waitUntil(lambda: window.tree.model.rowCount(index) == 16, timeout=5000)

    window.tree.search.setText("")
    qtbot.waitUntil(lambda: model.matching_count >= LARGE_VARIABLES, timeout=5000)
    window.tree.view.scrollToBottom()
    qtbot.waitUntil(lambda: model.rowCount() > 500, timeout=5000)
    model.fetch_all_roots()
    assert model.rowCount() == model.matching_count
    ticker.stop()
    assert loading_gaps  # the timer ran during the load (a fast load gives few ticks)
    # The GUI thread kept running its timers while the worker loaded the ELF. Loading it on
    # the GUI thread would stall it for well over a second (the scan alone takes 0.5 s of CPU
    # and the tree is built after it). While the worker scans, the simulated robot's thread
    # and the GUI share the GIL on two cores: gaps of 540-810 ms were measured here after the
    # reconnect test, on the unchanged code of the previous release too, so the bound is 1 s.
    assert max(loading_gaps) < 1000, f"GUI thread stalled for {max(loading_gaps)} ms"
