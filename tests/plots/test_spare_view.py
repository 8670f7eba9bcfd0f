"""The spare plot is built in steps, one per turn of the event loop, none of them most of the
whole; a plot taken while the steps are under way is finished at once and works as any other;
the plot built from parts is the same plot as one built in one go."""

from __future__ import annotations

import time

import numpy as np

from workbench.gui.plots.plot_panel import PlotPanel
from workbench.gui.plots.spare_view import SpareView
from workbench.plots.plot_model import CurveState, PlotState


def test_the_spare_plot_is_built_a_step_per_event(qtbot, monkeypatch) -> None:
    spare = SpareView()
    cpu_s: list[float] = []
    step = spare._step

    def timed_step() -> None:
        started = time.thread_time()
        step()
        cpu_s.append(time.thread_time() - started)

    spare._timer.timeout.disconnect()
    spare._timer.timeout.connect(timed_step)
    spare.prepare()
    qtbot.waitUntil(lambda: spare.view is not None, timeout=10000)
    assert len(cpu_s) >= 4  # several events, not one
    # Each against the whole, measured in the same run: built in one go it was all of it.
    assert max(cpu_s) < 0.6 * sum(cpu_s)
    view = spare.view
    qtbot.addWidget(view)
    assert view.legend.parentItem() is view.getViewBox()
    assert [line.label.format for line in view.cursors] == ["A", "B"]
    assert view.getViewBox() is view.getPlotItem().vb
    assert not view.getViewBox().autoRangeEnabled()[1]  # the value axis is ours to follow
    spare.discard()


def test_a_plot_taken_while_the_spare_is_half_built_is_finished_and_draws(qtbot) -> None:
    panel = PlotPanel()
    qtbot.addWidget(panel)
    panel.resize(700, 500)
    panel.show()
    t = np.arange(0.0, 5.0, 0.01)
    panel.store.add("a", 1000)
    panel.store.append("a", t, np.sin(t))
    spare = panel.spare
    spare._begin()
    spare._step()  # the view box only
    assert spare.building() and spare.view is None
    view = panel.add_plot(["a"])
    assert not spare.building()  # the steps left were done for the drop
    assert list(view.items) == ["a"] and view.isVisible()
    panel.cursors_on = False
    panel.set_cursors(True)
    assert all(line.scene() is view.scene() for line in view.cursors)
    qtbot.waitUntil(lambda: view.items["a"].xData is not None
                    and len(view.items["a"].xData) > 0, timeout=5000)
    # The same plot as one built in one go: its axes, legend place, grid.
    whole = type(view)(PlotState(curves=[CurveState("a")]))
    qtbot.addWidget(whole)
    for side in ("left", "bottom", "top", "right"):  # top and right stay hidden
        assert view.getAxis(side).isVisible() == whole.getAxis(side).isVisible()
        assert view.getAxis(side).grid == whole.getAxis(side).grid
        assert view.getAxis(side).autoSIPrefix == whole.getAxis(side).autoSIPrefix
        assert view.getAxis(side).linkedView() is view.getViewBox()
    assert [view.getAxis(side).isVisible() for side in ("left", "bottom", "top", "right")] \
        == [True, True, False, False]
    assert view.legend.opts["offset"] == whole.legend.opts["offset"]
    panel.shutdown()
