"""The Plots dock in a real window: drops from the tree, live data, cursors, statistics,
XY, trigger, export and the session file (pytest-qt, offscreen)."""

from __future__ import annotations

import csv
import json

import numpy as np
from PySide6.QtCore import QPointF, Qt
from PySide6.QtGui import QDragEnterEvent, QDropEvent
from PySide6.QtWidgets import QApplication

from workbench.model import session_file
from workbench.model.link_worker import LinkSettings, LinkState
from workbench.plots.plot_panel import PlotPanel

CONNECT_MS = 15_000


def wait_connected(qtbot, win) -> None:
    qtbot.waitUntil(lambda: win.bridge.state is LinkState.CONNECTED
                    and win.bridge.info is not None, timeout=CONNECT_MS)


def drop(widget, mime) -> bool:
    """Deliver a drag-enter and a drop of ``mime`` to ``widget`` as Qt would."""
    widget = widget.viewport() if hasattr(widget, "viewport") else widget  # scroll areas
    pos = QPointF(widget.width() / 2, widget.height() / 2)
    enter = QDragEnterEvent(pos, Qt.DropAction.CopyAction, mime, Qt.MouseButton.LeftButton,
                            Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(widget, enter)
    if not enter.isAccepted():
        return False
    event = QDropEvent(pos, Qt.DropAction.CopyAction, mime, Qt.MouseButton.LeftButton,
                       Qt.KeyboardModifier.NoModifier)
    QApplication.sendEvent(widget, event)
    return event.isAccepted()


def test_drop_from_tree_makes_plots_and_curves_that_fill_live(qtbot, window, sim_url) -> None:
    window.connect_to(LinkSettings(sim_url))
    wait_connected(qtbot, window)
    panel: PlotPanel = window.plots
    tree = window.tree.model
    # Onto the empty area: a new plot. A struct adds its numeric leaves.
    assert drop(panel.drop_zone, tree.mimeData([tree.index_of_path("sched_stats")]))
    assert len(panel.views) == 1
    first = panel.views[0]
    assert "sched_stats.cycle_counter" in first.items
    assert "sched_stats.uptime_ms" in first.items
    # Onto that plot: more curves in it, no new plot.
    assert drop(first, tree.mimeData([tree.index_of_path("fw_led_on")]))
    assert len(panel.views) == 1 and "fw_led_on" in first.items
    # Onto the empty area again: a second plot, its time axis linked to the first.
    assert drop(panel.drop_zone, tree.mimeData([tree.index_of_path("fw_active_module")]))
    assert len(panel.views) == 2
    assert panel.views[1].getViewBox().linkedView(0) is first.getViewBox()
    # Data streams in from the firmware and is drawn.
    qtbot.waitUntil(lambda: panel.store.count("sched_stats.cycle_counter") > 30, timeout=8000)

    def drawn_points() -> int:
        x, _ = first.items["sched_stats.cycle_counter"].getData()
        return 0 if x is None else len(x)

    qtbot.waitUntil(lambda: drawn_points() > 5, timeout=5000)
    assert panel.acquisition is not None and panel.acquisition.mode == "stream"
    assert "stream" in panel.status.text()
    # Pause: the view stops while the buffer keeps filling.
    panel.set_paused(True)
    drawn = first.items["sched_stats.cycle_counter"].getData()[0].copy()
    count = panel.store.count("sched_stats.cycle_counter")
    qtbot.waitUntil(lambda: panel.store.count("sched_stats.cycle_counter") > count + 10,
                    timeout=5000)
    qtbot.wait(100)
    assert np.array_equal(first.items["sched_stats.cycle_counter"].getData()[0], drawn)
    panel.set_paused(False)
    panel.set_arrangement("tabbed")
    assert panel.tabs.count() == 2 and panel.tabs.isVisible()


def _known_panel(qtbot) -> PlotPanel:
    panel = PlotPanel()
    qtbot.addWidget(panel)
    panel.resize(800, 600)
    panel.show()
    t = np.arange(0, 10, 0.01)
    for name, values in (("sine", np.sin(2 * np.pi * t)), ("ramp", t.copy())):
        panel.store.add(name, 2000)
        panel.store.append(name, t, values)
    panel.add_plot(["sine", "ramp"])
    panel.add_plot(["ramp"], xy=True)
    panel.add_to_plot(panel.views[1], ["sine"])
    return panel


def test_cursors_and_statistics_on_known_data(qtbot) -> None:
    panel = _known_panel(qtbot)
    panel.set_cursor_positions(2.0, 3.0)
    rows = panel.readout_rows()
    assert rows[0].startswith("A = 2.0000 s   B = 3.0000 s   Δt = 1.0000 s")
    sine = next(r for r in rows if r.startswith("sine"))
    fields = sine.split()
    # One full period of a sine between the cursors: min -1, max 1, mean 0, rms 1/√2.
    assert float(fields[1]) == -1 and float(fields[2]) == 1
    assert abs(float(fields[3])) < 0.01
    assert abs(float(fields[5]) - 2 ** -0.5) < 0.01
    ramp = next(r for r in rows if r.startswith("ramp")).split()
    assert float(ramp[1]) == 2.0 and float(ramp[2]) == 3.0 and float(ramp[6]) == 1.0  # Δy
    panel.shutdown()


def test_xy_plot_draws_one_variable_against_another(qtbot) -> None:
    panel = _known_panel(qtbot)
    xy = panel.views[1]
    assert xy.state.x_path == "ramp" and [c.path for c in xy.state.curves] == ["sine"]
    panel._draw(0.0, 1.0)
    x, y = xy.items["sine"].getData()
    assert np.allclose(x, np.arange(0, 1.001, 0.01)[: len(x)])
    assert np.allclose(y, np.sin(2 * np.pi * x))
    panel.shutdown()


def test_trigger_pauses_on_a_window_around_the_edge(qtbot) -> None:
    panel = _known_panel(qtbot)
    panel.span_s = 2.0
    panel.trigger_channel.setCurrentText("ramp")
    panel.trigger_level.setValue(5.0)
    panel.trigger_pre.setValue(0.25)
    panel.trigger_armed_at = 1.0
    panel._check_trigger(10.0)
    assert panel.paused
    x0, x1 = panel.visible_window()
    assert abs(x0 - 4.5) < 1e-6 and abs(x1 - 6.5) < 1e-6  # 0.5 s of pre-trigger history
    panel.shutdown()


def test_export_csv_png_svg(qtbot, tmp_path) -> None:
    panel = _known_panel(qtbot)
    rows = panel.export_csv(tmp_path / "all.csv", visible_only=False)
    assert rows == 1000
    with open(tmp_path / "all.csv", newline="") as handle:
        table = list(csv.reader(handle))
    assert table[0] == ["target_time_s", "sine", "ramp"]
    assert table[101][0] == "1.000000" and float(table[101][2]) == 1.0
    for view in panel.views:
        view.setXRange(2.0, 3.0, padding=0)
    visible = panel.export_csv(tmp_path / "visible.csv")
    assert 95 <= visible <= 102
    assert panel.export_png(tmp_path / "plot.png")
    assert (tmp_path / "plot.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    panel.export_svg(tmp_path / "plot.svg")
    assert "<svg" in (tmp_path / "plot.svg").read_text()
    panel.shutdown()


def test_plots_are_part_of_the_session_file(qtbot, window, tmp_path) -> None:
    panel = window.plots
    panel.add_plot(["a.b", "c"])
    panel.add_plot(["x"], xy=True)
    panel.add_to_plot(panel.views[1], ["y"])
    panel.views[0].state.curves[1].scale = 2.5
    panel.set_history(120)
    panel.set_arrangement("tabbed")
    path = tmp_path / "session.json"
    assert window.save_session(path)
    saved = json.loads(path.read_text())["plots"]
    assert saved["arrangement"] == "tabbed" and saved["history_s"] == 120
    panel.clear_plots()
    assert window.open_session(path, connect=False)
    assert [v.state.paths() for v in panel.views] == [["a.b", "c"], ["x", "y"]]
    assert panel.views[0].state.curves[1].scale == 2.5
    assert panel.views[1].state.xy
    # A damaged plots section refuses the whole session.
    bad = json.loads(path.read_text())
    bad["plots"]["plots"][0]["curves"][0]["color"] = "red"
    path.write_text(json.dumps(bad))
    try:
        session_file.load(path)
    except session_file.SessionError as exc:
        assert "colour" in str(exc)
    else:
        raise AssertionError("a bad colour was accepted")
