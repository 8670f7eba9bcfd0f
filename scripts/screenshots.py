"""Re-capture the README's screenshots from the real application at work on the simulated robot.

Run with ``QT_QPA_PLATFORM=offscreen .venv/bin/python scripts/screenshots.py [OUT_DIR]``. It
opens the main window on ``sim://``, starts the walk from the command bar's direction pad,
drops the walk's foot targets, the sway and the gyro rates onto plots, expands a struct in the
variable tree, watches a few variables, and after some seconds of walking grabs the whole
window and the docks the README shows (``window.png``, ``tree.png``, ``watch.png``,
``log.png``, ``robot.png``, ``plots-stacked-xy.png``). Nothing is staged: every curve and
value is what the firmware produced in that run. The tuning dock's capture is made by the
tuning experiments (``docs/tuning.md``), since it needs runs to overlay.
"""

from __future__ import annotations

import sys
from pathlib import Path

from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication

from firmware_bridge.protocol import LogLevel
from workbench.gui.gc_guard import collect_in_gui_thread
from workbench.gui.main_window import MainWindow
from workbench.model.link_worker import LinkSettings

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
DOCKS = {"tree": "tree.png", "watch": "watch.png", "log": "log.png", "robot": "robot.png",
         "plots": "plots-stacked-xy.png"}


def main(out: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)
    app = QApplication.instance() or QApplication(sys.argv[:1])
    collect_in_gui_thread(app)
    window = MainWindow()
    window.resize(1600, 1000)
    window.show()
    window.log_panel.set_level(LogLevel.parse("debug"))
    failures: list[str] = []

    def on_connected(_info: object) -> None:
        window.watch.model.add_paths(WATCH)
        index = window.tree.model.index_of_path("walk_state")
        if index.isValid():
            window.tree.view.expand(index)
            window.tree.view.scrollTo(index, window.tree.view.ScrollHint.PositionAtTop)
        for paths in TIME_PLOTS:
            window.plots.add_plot(paths)
        for paths in XY_PLOTS:
            window.plots.add_plot(paths, xy=True)
        window.tree.live_box.setChecked(True)
        window.commands.buttons["pad ↑"].click()
        QTimer.singleShot(int(WALK_SECONDS * 1000), capture)

    def capture() -> None:
        window.plots.autoscale()
        for name, file in (("window", "window.png"), *DOCKS.items()):
            widget = window if name == "window" else window.docks[name]
            if not widget.grab().save(str(out / file)):
                failures.append(file)
        window.close()
        app.quit()

    window.bridge.connected.connect(on_connected)
    window.connect_to(LinkSettings("sim://"))
    QTimer.singleShot(60_000, app.quit)  # a target that never connects must not hang this
    app.exec()
    window.shutdown()
    for file in failures:
        print(f"screenshots: could not save {file}", file=sys.stderr)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("screenshots")))
