"""The Plots dock's A/B cursors: shown on every time plot, moved together (the time axis is
shared), riding with the window while the plots run and staying at their time when paused.

A mixin of ``PlotPanel`` (kept apart so the panel stays about its plots and their drawing).
"""

from __future__ import annotations

from typing import Any

import pyqtgraph as pg

from workbench.plots import readout


class PanelCursors:
    views: list[Any]
    cursors_on: bool
    cursor_fractions: list[float]
    cursor_action: Any
    pause_action: Any
    state: Any

    def _window_or_latest(self) -> tuple[float, float]:
        raise NotImplementedError

    def _update_readout(self, t0: float | None = None, t1: float | None = None) -> None:
        raise NotImplementedError

    def set_cursors(self, on: bool) -> None:
        self.cursors_on = self.state.cursors = on
        if self.cursor_action.isChecked() != on:
            self.cursor_action.setChecked(on)
        times = readout.cursor_times(self.cursor_fractions, *self._window_or_latest())
        for view in self.views:
            if not view.state.xy:
                view.show_cursors(times if on else None)
        self._update_readout()

    def set_cursor_positions(self, a: float, b: float) -> None:
        if not self.cursors_on:
            self.set_cursors(True)
        for view in self.views:
            view.place_cursors([a, b])
        self._keep_cursor_fractions()
        self._update_readout()

    def _keep_cursor_fractions(self) -> None:
        """Remember where in the window the cursors are, for when they ride with it again."""
        positions = self.cursor_positions()
        t0, t1 = self._window_or_latest()
        if positions is not None and t1 > t0:
            self.cursor_fractions = readout.cursor_fractions(positions, t0, t1)

    def _ride_cursors(self, t0: float, t1: float) -> None:
        # While the plots run the cursors keep their place on screen, as an oscilloscope's
        # do; paused (or dragged, which pauses) they stay at their time for measuring.
        if not self.cursors_on:
            return
        times = readout.cursor_times(self.cursor_fractions, t0, t1)
        for view in self.views:
            if not view.state.xy:
                view.place_cursors(times, quiet=True)  # one read-out update per frame at most

    def _cursor_dragged(self, _line: pg.InfiniteLine) -> None:
        self.pause_action.setChecked(True)

    def _cursor_moved(self, line: pg.InfiniteLine) -> None:
        # Every plot's cursor follows the one that moved: the time axis is shared.
        for view in self.views:
            view.follow_cursor(line)
        self._update_readout()

    def cursor_positions(self) -> tuple[float, float] | None:
        for view in self.views:
            if not view.state.xy:
                return float(view.cursors[0].value()), float(view.cursors[1].value())
        return None
