"""A big drop's curves come a slice per turn of the event loop (``CurveFeed``): no event of
the GUI thread adds more than a slice, the first slice comes with the drop itself, the legend
is sized once when the last curve is there, and later drops, removals, clearing and closing
while slices are pending leave the plots as the state says."""

from __future__ import annotations

import time

import numpy as np
import pyqtgraph as pg

from workbench.gui.plots import curve_feed
from workbench.gui.plots.plot_panel import PlotPanel

STRUCT = [f"robot_joints[{k}].angle" for k in range(32)]


def filled_panel(qtbot, names: list[str]) -> PlotPanel:
    panel = PlotPanel()
    qtbot.addWidget(panel)
    panel.resize(900, 600)
    panel.show()
    t = np.arange(0.0, 5.0, 0.01)
    for k, name in enumerate(names):
        panel.store.add(name, 1000)
        panel.store.append(name, t, np.sin(t + k))
    return panel


def legend_paths(view) -> list[str]:
    by_item = {id(item): path for path, item in view.items.items()}
    return [by_item[id(sample.item)] for sample, _label in view.legend.items]


def test_a_struct_of_32_fields_is_added_a_slice_per_event(qtbot, monkeypatch) -> None:
    panel = filled_panel(qtbot, STRUCT)
    panel.spare.prepare()
    qtbot.waitUntil(lambda: panel.spare.view is not None, timeout=5000)
    sizings = []
    original = pg.LegendItem.updateSize
    monkeypatch.setattr(pg.LegendItem, "updateSize",
                        lambda legend: (sizings.append((legend, len(legend.items))),
                                        original(legend))[1])
    counts: list[int] = []  # curves of the plot after each event that added some
    cpu_s: list[float] = []  # each such event's GUI-thread CPU time
    step = panel.feed._step

    def timed_step() -> None:
        started = time.thread_time()
        step()
        cpu_s.append(time.thread_time() - started)
        counts.append(len(view.items))

    monkeypatch.setattr(panel.feed, "_step", timed_step)
    panel.feed._timer.timeout.disconnect()
    panel.feed._timer.timeout.connect(panel.feed._step)

    started = time.thread_time()
    view = panel.add_plot(STRUCT)
    cpu_s.append(time.thread_time() - started)
    counts.append(len(view.items))
    assert 0 < counts[0] <= curve_feed.SLICE_CURVES  # the plot answers the drop at once
    assert panel.curves_pending(view)
    qtbot.waitUntil(lambda: not panel.curves_pending(), timeout=10000)

    assert list(view.items) == STRUCT and legend_paths(view) == STRUCT
    added = np.diff([0, *counts])
    assert max(added) <= curve_feed.SLICE_CURVES  # no event added more than a slice
    assert len([n for n in added if n]) >= len(STRUCT) / curve_feed.SLICE_CURVES
    # What one event costs, against the whole drop measured in the same run (so a loaded
    # machine stretches both): in one go it was all of it.
    assert max(cpu_s) < 0.5 * sum(cpu_s)
    # Sized once with rows, at the end (the spare plot's empty legend is sized as it is taken).
    assert [n for legend, n in sizings if legend is view.legend and n] == [32]
    columns = view.legend.layout.columnCount() // 2
    row_px = max(label.boundingRect().height() for _, label in view.legend.items)
    assert view.legend.boundingRect().height() >= -(-32 // columns) * row_px * 0.9
    panel.shutdown()


def test_drops_and_removals_while_slices_are_pending(qtbot) -> None:
    extra = ["late.a", "late.b"]
    panel = filled_panel(qtbot, [*STRUCT, *extra])
    view = panel.add_plot(STRUCT)
    assert panel.curves_pending(view)
    first = list(view.items)
    panel.remove_path(first[0])  # one already there
    panel.remove_path(STRUCT[-1])  # one not yet there: it never comes
    panel.add_to_plot(view, extra)  # a second drop on the plot still being fed
    qtbot.waitUntil(lambda: not panel.curves_pending(), timeout=10000)
    wanted = [*STRUCT[1:-1], *extra]
    assert [c.path for c in view.state.curves] == wanted
    assert list(view.items) == wanted and legend_paths(view) == wanted
    assert len(view.legend.items) == len(wanted)
    assert len([i for i in view.plotItem.items if i in view.items.values()]) == len(wanted)
    panel.shutdown()


def test_clearing_or_closing_while_slices_are_pending(qtbot) -> None:
    panel = filled_panel(qtbot, STRUCT)
    panel.add_plot(STRUCT)
    panel.add_plot(STRUCT[:20])
    assert panel.curves_pending()
    panel.clear_plots()
    assert not panel.curves_pending() and not panel.views
    view = panel.add_plot(STRUCT[:10])  # the feed goes on with the new plot
    qtbot.waitUntil(lambda: not panel.curves_pending(), timeout=10000)
    assert list(view.items) == STRUCT[:10]

    panel.add_plot(STRUCT)
    assert panel.curves_pending()
    panel.shutdown()  # closing the dock: no slice comes after
    assert not panel.curves_pending()
    qtbot.wait(50)
    assert not panel.feed._timer.isActive()
