"""One plot built ahead, while the window is idle, for the next drop that makes a new plot.

Building a pyqtgraph plot (its scene, view box, four axes, their menus: some 400 signal
connections) costs the GUI thread a large part of a drop that makes a new plot; with the
curves of a struct added too, the drop took well over the 50 ms a user may wait for an answer
to an action. ``SpareView`` builds an empty ``PlotView`` a moment after it is asked to
(``prepare``), when nothing else is waiting, and ``take`` hands it over with the new plot's
state (or builds one on the spot if none is ready, or for an XY plot, which is laid out
differently from the start).
"""

from __future__ import annotations

from PySide6.QtCore import QTimer

from workbench.plots.plot_model import PlotState

from .plot_view import PlotView

PREPARE_AFTER_MS = 300  # after the action that asked: not part of it


class SpareView:
    def __init__(self, view_class: type[PlotView] = PlotView) -> None:
        self.view_class = view_class  # a panel's own kind of plot (the offline one's, say)
        self.view: PlotView | None = None
        self._timer = QTimer()
        self._timer.setObjectName("spare plot")
        self._timer.setSingleShot(True)
        self._timer.setInterval(PREPARE_AFTER_MS)
        self._timer.timeout.connect(self._build)

    def prepare(self) -> None:
        """Build a spare plot soon, unless one is ready or on its way."""
        if self.view is None and not self._timer.isActive():
            self._timer.start()

    def _build(self) -> None:
        if self.view is None:
            self.view = self.view_class(PlotState())

    def take(self, state: PlotState) -> PlotView:
        """A plot of ``state``: the spare one if it is ready, else a new one."""
        view = self.view
        if view is None or state.xy:
            view = self.view_class(state)
        else:
            self.view = None
            view.adopt(state)
        self.prepare()
        return view

    def discard(self) -> None:
        self._timer.stop()
        if self.view is not None:
            self.view.deleteLater()
            self.view = None
