"""Curves of a big drop added a few at a time, one slice per turn of the event loop.

pyqtgraph costs the GUI thread a few milliseconds for every curve it adds to a plot (the item,
its legend row, the scene's bookkeeping), so dropping a struct of thirty-two fields in one go
held every key, click and frame back for 100–200 ms on a loaded machine. ``CurveFeed`` brings
a plot's curves up to its state in slices of at most ``SLICE_CURVES`` (fewer once a slice has
had ``SLICE_BUDGET_S`` of the GUI thread): the first slice at once, so the plot answers the
drop visibly, the rest from a zero-interval timer, each slice its own event, with the other
events of the window between them. A plot's legend is held while its curves
come and sized once, when the last is there. A later drop, an edit or a removal on a plot that
is still being fed goes through the feed too (``rebuild``), so it sees the plot's state as it
is then; a plot closed or cleared meanwhile is dropped from the queue (``forget``, ``stop``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING

import shiboken6
from PySide6.QtCore import QTimer

if TYPE_CHECKING:
    from .plot_view import PlotView

SLICE_CURVES = 8  # at most, per slice: 1-2 ms each on a quiet machine, 3-6 ms on a loaded one
# Of the GUI thread's CPU time: no more curves in a slice after it. Not much less: on a loaded
# machine every turn of the event loop waits for the CPU, so more slices take longer in all.
SLICE_BUDGET_S = 0.025


class CurveFeed:
    def __init__(self, on_slice: Callable[[PlotView], None] | None = None,
                 slice_curves: int = SLICE_CURVES) -> None:
        self.on_slice = on_slice  # after each slice: new curves want their data drawn
        self.slice_curves = slice_curves
        self.pending: list[PlotView] = []  # plots with curves still to add, oldest first
        self._timer = QTimer()
        self._timer.setObjectName("curve feed")
        self._timer.setSingleShot(True)
        self._timer.setInterval(0)
        self._timer.timeout.connect(self._step)

    def rebuild(self, view: PlotView) -> None:
        """Match ``view``'s curves to its state: removals and edits now, the first slice of
        new curves now, the rest in later turns of the event loop."""
        if view not in self.pending:
            view.legend.hold()
            self.pending.append(view)
        self._feed(view)

    def busy(self, view: PlotView | None = None) -> bool:
        """Curves still to add (to ``view``, or to any plot)."""
        return view in self.pending if view is not None else bool(self.pending)

    def forget(self, view: PlotView) -> None:
        """``view`` is going away: no more slices for it."""
        if view in self.pending:
            self.pending.remove(view)
            if shiboken6.isValid(view):
                view.legend.release()

    def stop(self) -> None:
        self._timer.stop()
        for view in list(self.pending):
            self.forget(view)

    def _feed(self, view: PlotView) -> None:
        # A curve at a time until the slice is full or has had its share of the GUI thread:
        # on a loaded machine each curve costs several times what it does on a quiet one.
        started = time.thread_time()
        done = view.rebuild(limit=1)
        added = 1
        while not done and added < self.slice_curves and \
                time.thread_time() - started < SLICE_BUDGET_S:
            done = view.rebuild(limit=1)
            added += 1
        if done:
            self.forget(view)  # releasing the legend sizes it, once
        elif not self._timer.isActive():
            self._timer.start()
        if self.on_slice is not None:
            self.on_slice(view)

    def _step(self) -> None:
        while self.pending and not shiboken6.isValid(self.pending[0]):
            self.pending.pop(0)  # deleted under us: nothing to add to
        if not self.pending:
            return
        view = self.pending[0]
        self._feed(view)
        if self.pending and not self._timer.isActive():
            self._timer.start()
