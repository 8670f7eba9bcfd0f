"""The Plots dock in a real window: drops from the tree, live data, cursors, statistics,
XY, trigger, export and the session file (pytest-qt, offscreen)."""

from __future__ import annotations

import csv
import json

import numpy as np
from PySide6.QtCore import QPointF, Qt
from PySide6.QtGui import QDragEnterEvent, QDropEvent
from PySide6.QtWidgets import QApplication, QDialogButtonBox

from workbench.gui.plots.live_curve import LiveCurve
from workbench.gui.plots.plot_panel import PlotPanel
from workbench.model import session_file
from workbench.model.link_worker import LinkSettings, LinkState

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
    assert panel.acquisition_mode == "stream"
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
    # Cursors between samples: Δy uses the samples held at A and B (2.00 and 3.50).
    panel.set_cursor_positions(2.005, 3.505)
    ramp = next(r for r in panel.readout_rows() if r.startswith("ramp")).split()
    assert float(ramp[6]) == 1.5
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
    panel.set_cursors(True)
    path = tmp_path / "session.json"
    assert window.save_session(path)
    saved = json.loads(path.read_text())["plots"]
    assert saved["arrangement"] == "tabbed" and saved["history_s"] == 120
    assert saved["cursors"] is True
    panel.clear_plots()
    panel.set_cursors(False)
    assert window.open_session(path, connect=False)
    assert [v.state.paths() for v in panel.views] == [["a.b", "c"], ["x", "y"]]
    assert panel.views[0].state.curves[1].scale == 2.5
    assert panel.views[1].state.xy
    assert panel.cursors_on and panel.cursor_action.isChecked()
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


def _double_click(view, scene_pos) -> None:
    """A real double-click on the plot's viewport, as Qt delivers one."""
    from PySide6.QtCore import QEvent
    from PySide6.QtGui import QMouseEvent

    pos = QPointF(view.mapFromScene(scene_pos))
    left, none = Qt.MouseButton.LeftButton, Qt.MouseButton.NoButton
    for kind, buttons in ((QEvent.Type.MouseButtonPress, left),
                          (QEvent.Type.MouseButtonRelease, none),
                          (QEvent.Type.MouseButtonDblClick, left),
                          (QEvent.Type.MouseButtonRelease, none)):
        event = QMouseEvent(kind, pos, QPointF(view.viewport().mapToGlobal(pos.toPoint())),
                            left, buttons, Qt.KeyboardModifier.NoModifier)
        QApplication.sendEvent(view.viewport(), event)


def test_legend_double_click_edits_colour_visibility_scale_and_offset(qtbot) -> None:
    panel = _known_panel(qtbot)
    view = panel.views[0]
    panel._draw(0.0, 10.0)
    _sample, label = next((s, lbl) for s, lbl in view.legend.items if lbl.text == "ramp")
    _double_click(view, label.sceneBoundingRect().center())
    dialog = panel.curve_dialog
    assert dialog is not None and dialog.isVisible() and dialog.curve.path == "ramp"
    # A bad colour: refused with a reason, and accepting anyway changes nothing.
    dialog.color_edit.setText("#12345z")
    ok = dialog.buttons.button(QDialogButtonBox.StandardButton.Ok)
    assert not ok.isEnabled() and "colour" in dialog.error.text()
    dialog.accept()
    assert dialog.isVisible() and view.state.curves[1].color != "#12345z"
    dialog.color_edit.setText("#00aa00")
    dialog.scale_spin.setValue(2.0)
    dialog.offset_spin.setValue(-1.0)
    ok.click()
    ramp = view.state.curves[1]
    assert (ramp.color, ramp.scale, ramp.offset) == ("#00aa00", 2.0, -1.0)
    item = view.items["ramp"]
    assert item.opts["pen"].color().name() == "#00aa00"
    assert "ramp ×2 -1" in next(lbl.text for s, lbl in view.legend.items if s.item is item)
    x, y = item.getData()
    assert np.allclose(y, 2.0 * x - 1.0)  # drawn scaled and offset at once
    # Hide it, through the dialog again; Cancel afterwards changes nothing.
    panel.edit_curve(view, "ramp").visible_box.setChecked(False)
    panel.curve_dialog.buttons.button(QDialogButtonBox.StandardButton.Ok).click()
    assert not ramp.visible and not view.items["ramp"].isVisible()
    cancelled = panel.edit_curve(view, "ramp")
    cancelled.scale_spin.setValue(99.0)
    cancelled.reject()
    assert ramp.scale == 2.0
    # Remove it.
    panel.edit_curve(view, "ramp").remove_button.click()
    assert [c.path for c in view.state.curves] == ["sine"] and "ramp" not in view.items
    panel.shutdown()


def test_double_click_on_the_plot_area_opens_nothing(qtbot) -> None:
    panel = _known_panel(qtbot)
    view = panel.views[0]
    _double_click(view, view.getViewBox().sceneBoundingRect().center())
    assert panel.curve_dialog is None
    panel.shutdown()


def test_only_plots_on_screen_are_drawn_and_a_tab_is_drawn_when_shown(qtbot) -> None:
    panel = _known_panel(qtbot)
    panel.set_arrangement("tabbed")
    panel.tabs.setCurrentIndex(1)  # the XY plot in front, the time plot hidden
    qtbot.waitUntil(lambda: not panel.views[0].isVisible(), timeout=2000)
    panel._draw(0.0, 2.0)
    assert panel.views[0].items["sine"].getData()[0] is None or \
        len(panel.views[0].items["sine"].getData()[0]) == 0
    panel.set_paused(True)
    panel.views[0].setXRange(1.0, 2.0, padding=0)
    panel.tabs.setCurrentIndex(0)
    x, _ = panel.views[0].items["sine"].getData()
    assert x is not None and x[0] >= 1.0 and x[-1] <= 2.0  # drawn on coming into view
    panel.shutdown()


def test_value_axis_follows_the_data_until_the_user_zooms(qtbot) -> None:
    panel = _known_panel(qtbot)
    view = panel.views[0]
    panel._draw(0.0, 10.0)  # sine in -1..1, ramp 0..10
    y0, y1 = view.getViewBox().viewRange()[1]
    assert y0 <= -1.0 and y1 >= 10.0 and y1 - y0 < 2 * 11
    panel._draw(0.5, 9.5)  # still fits: the axis stays where it is
    assert view.getViewBox().viewRange()[1] == [y0, y1]
    view.getViewBox().sigRangeChangedManually.emit([False, True])  # as a wheel zoom does
    assert not view.follow_y and panel.paused
    view.setYRange(100, 200, padding=0)
    panel._draw(0.0, 10.0)
    assert view.getViewBox().viewRange()[1] == [100, 200]  # the user's zoom is kept
    view.setXRange(0.0, 10.0, padding=0)
    panel.autoscale()  # fits the window shown now, also while paused
    y0, y1 = view.getViewBox().viewRange()[1]
    assert view.follow_y and y0 <= -1.0 and 10.0 <= y1 < 100
    # pyqtgraph's own autorange button hands the value axis back to follow_range.
    view.follow_y = False
    view.getViewBox().enableAutoRange(axis="y")
    panel._draw(0.0, 10.0)
    assert view.follow_y and not view.getViewBox().autoRangeEnabled()[1]
    panel.shutdown()


def test_a_stack_labels_only_its_lowest_time_axis(qtbot) -> None:
    panel = _known_panel(qtbot)
    panel.add_plot(["sine"])
    top, _xy, bottom = panel.views
    assert not top.getAxis("bottom").style["showValues"]
    lowest = bottom.getAxis("bottom")
    assert lowest.style["showValues"] and lowest.label.isVisible()
    panel.set_arrangement("tabbed")  # each tab stands alone: all labelled
    assert top.getAxis("bottom").style["showValues"]
    panel.shutdown()


def test_a_short_plot_spreads_its_legend_over_columns_so_every_entry_shows(qtbot) -> None:
    panel = PlotPanel()
    qtbot.addWidget(panel)
    panel.resize(800, 300)
    panel.show()
    t = np.arange(0, 10, 0.01)
    names = [f"walk_state.target[{i}].x" for i in range(5)]
    for name in names:
        panel.store.add(name, 2000)
        panel.store.append(name, t, np.sin(t))
    panel.add_plot(names)
    panel.add_plot(names[:2])
    panel.add_plot(names[:1])
    view = panel.views[0]

    def entries_inside() -> bool:
        area = view.getViewBox().sceneBoundingRect()
        return all(area.contains(label.sceneBoundingRect())
                   for _sample, label in view.legend.items)

    # Three plots in 300 px: the five-curve legend cannot stand in one column of five rows.
    qtbot.waitUntil(lambda: view.legend.columnCount > 1 and entries_inside(), timeout=3000)
    panel.resize(800, 1400)  # tall enough for one column again
    qtbot.waitUntil(lambda: view.legend.columnCount == 1 and entries_inside(), timeout=3000)
    panel.shutdown()


def test_live_curve_knows_its_bounds_and_breaks_lines_at_nan(qtbot) -> None:
    curve = LiveCurve()
    finite = curve.show_data(np.array([0.0, 1.0, 2.0, 3.0]), np.array([1.0, np.nan, -2.0, 5.0]))
    assert finite.tolist() == [1.0, -2.0, 5.0] and curve.opts["connect"] == "finite"
    assert curve.dataBounds(0) == (0.0, 3.0) and curve.dataBounds(1) == (-2.0, 5.0)
    curve.show_data(np.array([0.0, 1.0]), np.array([4.0, 6.0]))
    assert curve.opts["connect"] == "all" and curve.dataBounds(1) == (4.0, 6.0)
    curve.setData(np.array([0.0, 1.0]), np.array([-9.0, 9.0]))  # not through show_data
    assert curve.dataBounds(1) == (-9.0, 9.0)  # computed by pyqtgraph, not stale


def test_cursors_ride_with_the_live_window_and_stay_put_when_paused(qtbot) -> None:
    panel = _known_panel(qtbot)
    end = panel.store.last_time()  # 9.99
    panel.views[0].setXRange(end - 4.0, end, padding=0)  # a window of 4 s
    panel.refresh()
    panel.set_cursors(True)
    a, b = panel.cursor_positions()
    assert abs(a - (end - 3.0)) < 1e-6 and abs(b - (end - 1.0)) < 1e-6  # 1/4 and 3/4 in

    def arrive(seconds: float) -> None:
        last = panel.store.last_time()
        t = last + np.arange(1, int(seconds * 100) + 1) * 0.01
        for name in ("sine", "ramp"):
            panel.store.append(name, t, t)

    arrive(1.0)
    panel.refresh()
    end = panel.store.last_time()
    a, b = panel.cursor_positions()
    assert abs(a - (end - 3.0)) < 1e-6 and abs(b - (end - 1.0)) < 1e-6  # same place on screen
    assert panel.readout_rows()[0].startswith(f"A = {a:.4f} s   B = {b:.4f} s   Δt = 2.0000 s")
    panel.views[0].cursors[1].sigDragged.emit(panel.views[0].cursors[1])  # the user drags B
    assert panel.paused
    panel.set_cursor_positions(end - 3.5, end - 0.5)
    arrive(1.0)
    panel.refresh()
    assert panel.cursor_positions() == (end - 3.5, end - 0.5)  # paused: they stay at their time
    panel.set_paused(False)
    panel.refresh()  # running again: they keep that place in the window
    end = panel.store.last_time()
    a, b = panel.cursor_positions()
    assert abs(a - (end - 3.5)) < 1e-6 and abs(b - (end - 0.5)) < 1e-6
    assert panel.settings()["cursors"] is True
    panel.shutdown()


def test_curves_of_a_new_plot_get_different_colours_and_the_live_span(qtbot) -> None:
    panel = _known_panel(qtbot)
    first = panel.views[0]
    colours = [c.color for c in first.state.curves] + [c.color for c in panel.views[1].state.curves]
    assert len(set(colours)) == len(colours) == 3  # sine, ramp, and the XY plot's sine
    view = panel.add_plot(["sine", "ramp"])
    assert len({c.color for c in view.state.curves} | set(colours)) == 5
    x0, x1 = view.getViewBox().viewRange()[0]
    assert abs((x1 - x0) - panel.span_s) < 1e-6  # not pyqtgraph's initial unit range
    panel.shutdown()
