"""The Plots dock's GUI-thread economy: a curve dropped on a full plot touches only itself
(the others keep their items, edits update them in place), and frames come less often when
drawing and painting them costs more than the plots' share of the GUI thread."""

from __future__ import annotations

import numpy as np

from workbench.gui.plots import frame_pacer
from workbench.gui.plots.plot_panel import PlotPanel


def filled_panel(qtbot, names: list[str]) -> PlotPanel:
    panel = PlotPanel()
    qtbot.addWidget(panel)
    panel.resize(900, 500)
    panel.show()
    t = np.arange(0.0, 5.0, 0.01)
    for k, name in enumerate(names):
        panel.store.add(name, 1000)
        panel.store.append(name, t, np.sin(t + k))
    return panel


def test_adding_and_editing_curves_keeps_the_other_curves_items(qtbot) -> None:
    names = [f"c{k}" for k in range(30)]
    panel = filled_panel(qtbot, [*names, "late"])
    view = panel.add_plot(names)
    qtbot.waitUntil(lambda: not panel.curves_pending(view))  # thirty come in slices
    before = dict(view.items)
    panel.add_to_plot(view, ["late"])
    assert list(view.items) == [*names, "late"]
    assert all(view.items[name] is before[name] for name in names)  # not built again
    assert len(view.legend.items) == 31

    curve = view.state.curves[3]
    curve.color, curve.scale = "#123456", 2.0
    view.rebuild()
    assert view.items["c3"] is before["c3"]
    assert view.items["c3"].opts["pen"].color().name() == "#123456"
    labels = [label.text for sample, label in view.legend.items if sample.item is before["c3"]]
    assert labels == ["c3 ×2"]

    panel.remove_path("c0")
    assert "c0" not in view.items and view.items["c1"] is before["c1"]
    assert len(view.legend.items) == 30


def test_costly_frames_come_less_often(qtbot) -> None:
    panel = filled_panel(qtbot, ["a"])
    view = panel.add_plot(["a"])
    fastest = int(1000 / frame_pacer.FRAME_HZ)
    assert panel.timer.interval() == fastest
    for _ in range(30):  # every frame's painting took 60 ms: the plots would take it all
        view.paint_s = 0.060
        panel.pacer.pace(panel.views)
    assert panel.timer.interval() >= 0.9 * 60 / frame_pacer.PLOT_SHARE
    assert panel.timer.interval() <= 1000 / frame_pacer.MIN_FRAME_HZ
    for _ in range(30):  # cheap again: back to the full rate
        view.paint_s = 0.001
        panel.pacer.pace(panel.views)
    assert panel.timer.interval() == fastest
