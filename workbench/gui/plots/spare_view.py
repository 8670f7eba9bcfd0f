"""One plot built ahead, while the window is idle and in steps, for the next drop that makes a
new plot.

Building a pyqtgraph plot (its scene, view box, four axes, their menus: some 400 signal
connections) costs the GUI thread a large part of a drop that makes a new plot; with the
curves of a struct added too, the drop took well over the 50 ms a user may wait for an answer
to an action. ``SpareView`` builds an empty ``PlotView`` a moment after it is asked to
(``prepare``), when nothing else is waiting, and ``take`` hands it over with the new plot's
state (or builds one on the spot if none is ready, or for an XY plot, which is laid out
differently from the start). Built in one go it was still one event of 60-100 ms on a loaded
machine, so it is built in steps, one per turn of the event loop: the view box, two axes, the
plot item with its menus, the legend, each A/B cursor (``ViewParts``), then the plot around
them; a ``take`` meanwhile finishes the steps left.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import pyqtgraph as pg
from PySide6.QtCore import QTimer

from workbench.plots.plot_model import PlotState

from .plot_view import CURSORS, BatchLegend, PlotView, SharedTicksAxis

PREPARE_AFTER_MS = 300  # after the action that asked: not part of it


@dataclass
class ViewParts:
    """What a ``PlotView`` is built around, built ahead one piece at a time."""

    view_box: Any = None
    axes: dict[str, Any] = field(default_factory=dict)
    plot_item: Any = None
    legend: BatchLegend | None = None
    cursors: list[pg.InfiniteLine] = field(default_factory=list)


class SpareView:
    def __init__(self, view_class: type[PlotView] = PlotView) -> None:
        self.view_class = view_class  # a panel's own kind of plot (the offline one's, say)
        self.view: PlotView | None = None
        self._parts: ViewParts | None = None
        self._steps: list[Callable[[], None]] = []
        self._timer = QTimer()
        self._timer.setObjectName("spare plot")
        self._timer.setSingleShot(True)
        self._timer.timeout.connect(self._step)

    def prepare(self) -> None:
        """Build a spare plot soon, unless one is ready or on its way."""
        if self.view is None and not self._steps and not self._timer.isActive():
            self._timer.setInterval(PREPARE_AFTER_MS)
            self._timer.start()

    def building(self) -> bool:
        """Some steps of the spare plot are done, not all."""
        return bool(self._steps)

    def _step(self) -> None:
        if self.view is not None:
            return
        if not self._steps:
            self._begin()
        self._steps.pop(0)()
        if self._steps:
            self._timer.setInterval(0)  # the next step at the next turn of the event loop
            self._timer.start()

    def _begin(self) -> None:
        parts = self._parts = ViewParts()
        view_class = self.view_class

        def view_box() -> None:
            parts.view_box = pg.ViewBox()

        def axes() -> None:
            # Only the two shown by default: an axis given to a PlotItem is shown.
            parts.axes = {"left": pg.AxisItem("left"), "bottom": SharedTicksAxis("bottom")}

        def plot_item() -> None:
            parts.plot_item = pg.PlotItem(viewBox=parts.view_box, axisItems=parts.axes)

        def legend() -> None:
            parts.legend = view_class.make_legend()

        def cursor() -> None:  # one line a step: each has its own label to lay out
            parts.cursors.append(view_class.make_cursor(*CURSORS[len(parts.cursors)]))

        def view() -> None:
            self.view = view_class(PlotState(), parts=parts)
            self._parts = None

        self._steps = [view_box, axes, plot_item, legend, cursor, cursor, view]

    def take(self, state: PlotState) -> PlotView:
        """A plot of ``state``: the spare one if it is ready (its steps finished now if they
        are under way), else a new one."""
        if state.xy:
            view = self.view_class(state)
        else:
            while self.view is None and self._steps:
                self._timer.stop()
                self._steps.pop(0)()
            view = self.view
            if view is None:
                view = self.view_class(state)
            else:
                self.view = None
                view.adopt(state)
        self.prepare()
        return view

    def discard(self) -> None:
        self._timer.stop()
        self._steps = []
        self._parts = None
        if self.view is not None:
            self.view.deleteLater()
            self.view = None
