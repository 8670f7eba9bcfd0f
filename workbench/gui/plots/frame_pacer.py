"""Pacing of the Plots dock's frames by what they cost the GUI thread.

A frame is the dock's drawing (the curves given their data) and then Qt's painting of every
plot. On a slow or busy machine one frame can cost more than the frame period, and then the
plots alone fill the GUI thread: every key, click and the tree's and watch list's refreshes
wait behind them. ``FramePacer`` keeps a smoothed cost of the last frames and stretches the
dock's timer so that the plots take at most ``PLOT_SHARE`` of the GUI thread, between
``FRAME_HZ`` when frames are cheap and ``MIN_FRAME_HZ`` when they are not.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from typing import Any

from PySide6.QtCore import QTimer

FRAME_HZ = 40
PLOT_SHARE = 0.6
MIN_FRAME_HZ = 8
SMOOTHING = 0.3  # of the newest frame's cost in the running figure


class FramePacer:
    """Sets ``timer``'s interval from each frame's cost (see the module docstring)."""

    def __init__(self, timer: QTimer) -> None:
        self.timer = timer
        self.cost_s = 0.0  # drawing and painting one frame, smoothed
        self.draw_s = 0.0  # the last frame's drawing
        timer.setInterval(int(1000 / FRAME_HZ))

    def timed(self, draw: Callable[..., None], *args: Any) -> None:
        """Draw a frame (``draw(*args)``), noting how long it took."""
        started = time.perf_counter()
        draw(*args)
        self.draw_s = time.perf_counter() - started

    def pace(self, views: Sequence[Any]) -> None:
        """Before a frame: add to the last one's drawing the painting the ``views`` did since
        (their ``paint_s``, reset here) and space the next frames by the smoothed cost."""
        painted = 0.0
        for view in views:
            painted += view.paint_s
            view.paint_s = 0.0
        self.cost_s += SMOOTHING * (self.draw_s + painted - self.cost_s)
        wanted_ms = self.cost_s / PLOT_SHARE * 1000.0
        interval = int(min(max(wanted_ms, 1000.0 / FRAME_HZ), 1000.0 / MIN_FRAME_HZ))
        if interval != self.timer.interval():
            self.timer.setInterval(interval)
