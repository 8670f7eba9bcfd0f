"""Re-capture the README's screenshots from the real application at work on the simulated robot.

Run with ``QT_QPA_PLATFORM=offscreen .venv/bin/python scripts/screenshots.py [OUT_DIR]``. First
it opens the main window on ``sim://``, starts the walk from the command bar's direction pad,
drops the walk's foot targets, the sway and the gyro rates onto plots and each foot's lift
against its forward position onto XY plots, expands a struct in the variable tree, watches a
few variables, and after some seconds of walking grabs the whole window at 1920x1080 and the
panels the README shows (``window.png``, ``tree.png``, ``watch.png``, ``log.png``,
``robot.png``, ``plots-stacked-xy.png``); then the same at 1366x768
(``window-1366x768.png``). Then, in a fresh window, the Tuning tab runs live pushes with the
default gains and with the ankle pitch controller's Kp at 0, and a joint-offset pulse, and is
captured with their overlay (``tuning.png``). Nothing is staged: every curve and value is what
the firmware produced in that run. Settings, sessions and gain sets go to a temporary folder.
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

STATE_DIR = tempfile.mkdtemp(prefix="workbench-screenshots-")
for _name in ("XDG_CONFIG_HOME", "XDG_STATE_HOME", "XDG_CACHE_HOME", "XDG_DATA_HOME"):
    os.environ[_name] = os.path.join(STATE_DIR, _name.lower())

from PySide6.QtCore import QEventLoop  # noqa: E402
from PySide6.QtWidgets import QApplication, QWidget  # noqa: E402

from workbench.gui.gc_guard import collect_in_gui_thread  # noqa: E402
from workbench.gui.main_window import MainWindow  # noqa: E402
from workbench.model.link_worker import LinkSettings  # noqa: E402
from workbench.model.records import LogLevel  # noqa: E402

WALK_SECONDS = 9.0
TIME_PLOTS = (
    ["walk_state.target[0].x", "walk_state.target[1].x", "walk_state.sway"],
    ["robot_gyro_rad_s[0]", "robot_gyro_rad_s[1]"],
)
XY_PLOTS = (["walk_state.foot[0].x", "walk_state.foot[0].lift"],
            ["walk_state.foot[1].x", "walk_state.foot[1].lift"])
WATCH = ["sched_stats.cycle_counter", "sched_stats.overruns", "walk_state.steps",
         "walk_state.support", "attitude_state.roll", "attitude_state.pitch",
         "head_reflex_state.triggers"]
DOCKS = {"tree": "tree.png", "watch": "watch.png", "log": "log.png", "robot": "robot.png"}
# The whole window at the two screen sizes the README shows; the docks from the first.
WINDOW_SIZES = {(1920, 1080): "window.png", (1366, 768): "window-1366x768.png"}
PUSH_NS = 1.1  # N·s over 0.1 s from behind: a clear sway the standing robot survives


class Timeout(RuntimeError):
    pass


def spin_until(app: QApplication, done: Callable[[], bool], timeout_s: float = 30.0) -> None:
    """Run the event loop until ``done()``; a target that never answers raises ``Timeout``."""
    end = time.monotonic() + timeout_s
    while not done():
        if time.monotonic() > end:
            raise Timeout(f"gave up after {timeout_s} s")
        app.processEvents(QEventLoop.ProcessEventsFlag.AllEvents, 50)


def spin_for(app: QApplication, seconds: float) -> None:
    end = time.monotonic() + seconds
    spin_until(app, lambda: time.monotonic() > end, seconds + 1.0)


def save(widget: QWidget, path: Path, failures: list[str]) -> None:
    if not widget.grab().save(str(path)):
        failures.append(path.name)


def open_window(app: QApplication, size: tuple[int, int] = (1920, 1080)) -> MainWindow:
    window = MainWindow(retry_interval=0.3)
    window.resize(*size)
    window.show()
    window.connect_to(LinkSettings("sim://"))  # its storage is under the XDG state folder
    spin_until(app, lambda: window.bridge.info is not None)
    return window


def capture_walking(app: QApplication, out: Path, failures: list[str],
                    size: tuple[int, int], file_name: str, docks: bool) -> None:
    window = open_window(app, size)
    try:
        window.log_panel.set_level(LogLevel.parse("debug"))
        window.watch.model.add_paths(WATCH)
        index = window.tree.model.index_of_path("walk_state")
        window.tree.view.expand(index)
        window.tree.view.scrollTo(index, window.tree.view.ScrollHint.PositionAtTop)
        for paths in TIME_PLOTS:
            window.plots.add_plot(paths)
        for paths in XY_PLOTS:
            window.plots.add_plot(paths, xy=True)
        window.tree.live_box.setChecked(True)
        window.commands.buttons["pad ↑"].click()
        spin_for(app, WALK_SECONDS)
        window.plots.autoscale()
        spin_for(app, 0.3)
        save(window, out / file_name, failures)
        if docks:
            for name, file in DOCKS.items():
                save(window.docks[name], out / file, failures)
            save(window.work_area, out / "plots-stacked-xy.png", failures)
    finally:
        window.shutdown()
        window.close()


def capture_tuning(app: QApplication, out: Path, failures: list[str]) -> None:
    window = open_window(app)
    try:
        panel = window.tuning
        spin_until(app, lambda: "balance.ankle_pitch.kp" in panel.rows)
        panel.save_set("default")
        panel.push_impulse.setValue(PUSH_NS)
        panel.push_at.setValue(0.5)
        for runs, without_pitch in ((1, False), (2, True)):
            if without_pitch:
                panel.rows["balance.ankle_pitch.kp"].spin.setValue(0.0)
                spin_for(app, 0.5)
                panel.save_set("no ankle pitch")
                window.connection.reset_body(None)
                spin_for(app, 1.5)
            panel.run_push()
            spin_until(app, lambda n=runs: len(panel.runs) == n)
        panel.load_set("default")
        window.connection.reset_body(None)
        spin_for(app, 1.5)
        panel.step_variable.setEditText("robot_joints[3].offset_units")
        panel.step_amplitude.setValue(10)
        panel.step_duration.setValue(0.3)
        panel.step_seconds.setValue(2.5)
        panel.run_step()
        spin_until(app, lambda: len(panel.runs) == 3)
        panel.plot_channel.setCurrentText("truth.tilt_deg")
        window.work_area.setCurrentWidget(window.work_area.widget(2))  # the Tuning tab
        spin_for(app, 0.5)
        save(window.work_area, out / "tuning.png", failures)
    finally:
        window.shutdown()
        window.close()


def main(out: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)
    app = QApplication.instance() or QApplication(sys.argv[:1])
    collect_in_gui_thread(app)
    failures: list[str] = []
    try:
        for index, (size, file_name) in enumerate(WINDOW_SIZES.items()):
            capture_walking(app, out, failures, size, file_name, docks=index == 0)
        capture_tuning(app, out, failures)
    except Timeout as exc:
        print(f"screenshots: {exc}", file=sys.stderr)
        return 1
    for file in failures:
        print(f"screenshots: could not save {file}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("screenshots")))
