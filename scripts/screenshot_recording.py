"""Capture the README's screenshot of a recording opened offline, cursors on a fall.

Run with ``QT_QPA_PLATFORM=offscreen .venv/bin/python scripts/screenshot_recording.py
[OUT_DIR]``. It opens the main window on ``sim://``, plots the torso's pitch and roll and the
gyro rates, presses *Record*, walks, pushes the robot hard from behind until it falls, stops
the recording, opens the file offline and puts cursor A on the push and cursor B where the
pitch passes 1.4 rad (on the ground), and saves ``recording-offline.png`` (the recording
window: its plots, the variables at cursor A, the log and commands at the cursor). Nothing
is staged: every sample is what the firmware produced in that run. Settings and the
recording go to a temporary folder.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from PySide6.QtWidgets import QApplication

# The neighbour's helpers; importing it also sends settings and sessions to its temporary
# folder (before any QApplication reads them).
from screenshots import STATE_DIR, spin_for, spin_until
from workbench.gui.gc_guard import collect_in_gui_thread
from workbench.gui.main_window import MainWindow
from workbench.model.commands import PushSpec
from workbench.model.link_worker import LinkSettings
from workbench.model.records import LogLevel
from workbench.record.overlay import find_mark, marks

PLOTS = (["attitude_state.pitch", "attitude_state.roll"],
         ["robot_gyro_rad_s[0]", "robot_gyro_rad_s[1]"])
WALK_S = 3.0
AFTER_PUSH_S = 4.0
PUSH = PushSpec(direction_deg=0.0, strength_ns=9.0, duration_s=0.15)  # from behind: it falls
FALLEN_RAD = 1.4  # some 80 degrees: on the ground


def record_a_fall(app: QApplication, path: Path) -> None:
    window = MainWindow(retry_interval=0.3)
    window.resize(1600, 1000)
    window.show()
    try:
        window.connect_to(LinkSettings("sim://"))
        spin_until(app, lambda: window.bridge.info is not None)
        window.log_panel.set_level(LogLevel.parse("debug"))
        for paths in PLOTS:
            window.plots.add_plot(paths)
        spin_until(app, lambda: window.plots.store.count(PLOTS[0][0]) > 10)
        window.recording.start(path)
        window.commands.buttons["pad ↑"].click()
        spin_for(app, WALK_S)
        window.connection.push(PUSH, None)
        spin_for(app, AFTER_PUSH_S)
        window.recording.stop(wait=True)
        if window.recording.last_error:
            raise RuntimeError(window.recording.last_error)
    finally:
        window.shutdown()
        window.close()


def capture(app: QApplication, path: Path, out: Path) -> None:
    window = MainWindow(retry_interval=0.3)  # not connected: only to open the recording
    try:
        view = window.recording.open(path)
        if view is None:
            raise RuntimeError(f"{path} did not open")
        view.resize(1600, 1000)
        recording = view.recording
        push = find_mark(marks(recording), "push")
        t, pitch = recording.column("attitude_state.pitch", 0)
        start = push.t if push is not None else float(t[0])
        over = np.flatnonzero((t > start) & (np.abs(pitch) > FALLEN_RAD))
        fall = float(t[over[0]]) if len(over) else start + 1.0
        view.plots.show_range(start - 1.5, fall + 1.5)
        view.plots.set_cursor_positions(start, fall)
        spin_for(app, 1.0)
        if not view.grab().save(str(out / "recording-offline.png")):
            raise RuntimeError("recording-offline.png not saved")
        print(f"push at {start:.2f} s, pitch past {FALLEN_RAD} rad at {fall:.2f} s: "
              f"{out / 'recording-offline.png'}")
    finally:
        window.shutdown()
        window.close()


def main() -> int:
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).parents[1] / "screenshots"
    out.mkdir(parents=True, exist_ok=True)
    app = QApplication.instance() or QApplication(sys.argv[:1])
    collect_in_gui_thread(app)
    path = Path(STATE_DIR) / "fall.mcap"
    record_a_fall(app, path)
    capture(app, path, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
