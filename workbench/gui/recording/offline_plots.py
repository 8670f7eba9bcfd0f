"""The Plots dock fed from a recording instead of a live acquisition.

``OfflinePlots`` is the live ``PlotPanel`` (the same plots, XY plots, A/B cursors, statistics,
legend and exports) whose store holds a whole recording (``Recording.store`` or an overlay of
two) and never grows: it stays paused, and its timer redraws only when the visible window has
moved (a pan, a zoom) or the cursors have, reduced to the plot's pixel columns on the
recording's arrays in place; its plots (``OfflineView``) repaint only the strips a moved
cursor uncovered. The statistics (between the cursors: up to the whole recording) come from
block summaries of the columns (``ColumnStats``: a window of any length costs a few hundred
microseconds per curve), worked out when the scrubbing rests and four times a second while it
goes on (as often as the live panel's), not once per cursor line moved.
Arming the trigger searches instead of waiting: the next edge after cursor A (or the window's
left edge) is brought into view, cursor A on it, and each further arming finds the next one.
``cursorMoved`` tells the window where A is (for the values and log lines at the cursor), 20
times a second at most.
"""

from __future__ import annotations

import time

from PySide6.QtCore import Signal

from workbench.acquire.buffers import SampleStore
from workbench.gui.plots.plot_panel import READOUT_ROWS, PlotPanel
from workbench.gui.plots.plot_view import PlotView
from workbench.plots import readout
from workbench.plots.plot_model import PlotState
from workbench.record.block_stats import ColumnStats

from .offline_view import OfflineView

REST_S = 0.15  # the scrubbing has stopped for this long: statistics now
BUSY_READOUT_S = 0.25  # and while it goes on, as often as the live panel's read-out
CURSOR_INTERVAL_S = 0.05  # the values and log at cursor A: 20 times a second at most


class OfflinePlots(PlotPanel):
    cursorMoved = Signal(float)  # cursor A's target time
    view_class = OfflineView

    def __init__(self, store: SampleStore, span: tuple[float, float]) -> None:
        super().__init__(None)
        self.store = store
        self.column_stats = ColumnStats(store)
        self._span = span
        self.paused = True
        self.pause_action.setChecked(True)
        self.pause_action.setEnabled(False)
        self.history.setEnabled(False)
        self.trigger_button.setText("Find next edge")
        self._drawn_window: tuple[object, ...] | None = None
        self._last_cursor: float | None = None
        self._readout_due = False
        self._moved_at = 0.0
        self._cursor_told_at = 0.0
        self.last_edge: float | None = None  # where the last search found an edge
        self.status.setText("recording: drag or zoom the plots, move the cursors")

    # ----- what the recording spans -----
    def set_store(self, store: SampleStore, span: tuple[float, float]) -> None:
        """Show another store (an overlay) spanning ``span`` (target s)."""
        self.store = store
        self.column_stats = ColumnStats(store)
        self._span = span
        self._drawn_window = None
        self._redraw_now()

    def span(self) -> tuple[float, float]:
        return self._span

    def show_range(self, t0: float, t1: float) -> None:
        for view in self.views:
            if not view.state.xy:
                view.setXRange(t0, t1, padding=0)
                break  # the others are linked
        self.refresh()

    def show_all(self) -> None:
        self.show_range(*self.span())

    # ----- the live panel's behaviour, offline -----
    def set_paused(self, paused: bool) -> None:
        super().set_paused(True)  # a recording does not run

    def _make_view(self, plot: PlotState) -> PlotView:
        window = self.visible_window()
        view = super()._make_view(plot)
        if not plot.xy:
            t0, t1 = window if window is not None and window[1] > window[0] else self.span()
            view.setXRange(t0, t1, padding=0)
        self._drawn_window = None
        return view

    def arm_trigger(self, on: bool) -> None:
        if not on:
            return
        self.trigger_button.blockSignals(True)
        self.trigger_button.setChecked(False)
        self.trigger_button.blockSignals(False)
        self.find_next_edge()

    def find_next_edge(self) -> float | None:
        """Bring the next trigger edge after cursor A (or the window's start) into view;
        its time, or None (said in the status line) when there is none."""
        window = self.visible_window() or self.span()
        cursors = self.cursor_positions() if self.cursors_on else None
        after = cursors[0] + 1e-9 if cursors is not None else window[0]
        span = max(window[1] - window[0], 1e-3)
        end = self.span()[1]
        capture = self.trigger.capture(self.store, after, end + span, span)
        if capture is None:
            self.status.setText(f"no {self.trigger_edge.currentText()} edge through "
                                f"{self.trigger_level.value():g} on "
                                f"{self.trigger_channel.currentText()} after {after:.3f} s")
            return None
        self.last_edge = capture.hit
        self.show_range(capture.t0, capture.t1)
        width = capture.t1 - capture.t0
        self.set_cursor_positions(capture.hit, capture.hit + 0.25 * width)
        self.status.setText(f"edge at t = {capture.hit:.4f} s on "
                            f"{self.trigger_channel.currentText()}")
        self.message.emit(self.status.text())
        return capture.hit

    def _update_readout(self, t0: float | None = None, t1: float | None = None) -> None:
        # Every cursor line of every plot reports its move: the statistics (over as much as
        # the whole recording: tens of ms) are worked out at a refresh once the scrubbing
        # rests, and once a second while it goes on.
        self._readout_due = True
        self._moved_at = time.monotonic()

    def set_cursor_positions(self, a: float, b: float) -> None:
        if not self.cursors_on:
            self.set_cursors(True)
        for view in self.views:
            view.place_cursors([a, b], quiet=True)  # the refresh says where they went
        self._keep_cursor_fractions()
        self._update_readout()

    def _readout_now(self) -> None:
        self._readout_due = False
        self._readout_at = time.monotonic()
        window = self.visible_window()
        t0, t1 = window if window is not None else (None, None)
        cursors = self.cursor_positions() if self.cursors_on else None
        table = readout.readout_table(self.store, self.state, cursors, t0, t1,
                                      self.column_stats.statistics)[:READOUT_ROWS]
        self.readout_paths = [path for path, _text in table]
        self.readout.setText("\n".join(text for _path, text in table))

    def refresh(self) -> None:
        """Draw when the window or the cursors moved (nothing else changes offline)."""
        if not self.views:
            return
        now = time.monotonic()
        if self._readout_due and (now - self._moved_at >= REST_S
                                  or now - self._readout_at >= BUSY_READOUT_S):
            self._readout_now()
        window = self.visible_window()
        if window is None:
            window = self.span()
        # What is drawn depends on the window, the store and which plots are on screen (one
        # that comes into view, a new tab, needs its curves).
        key = (window, tuple(v.shown() for v in self.views), len(self.views))
        generation = self.store.generation
        if key != self._drawn_window or generation != self._drawn_generation:
            self._drawn_window, self._drawn_generation = key, generation
            if window[1] > window[0]:
                for view in self.views:
                    if isinstance(view, OfflineView) and view.shown():
                        view.expect_full_repaint()
                self._draw(*window)
                self._settle_transforms()
                self._update_readout()
        cursors = self.cursor_positions() if self.cursors_on else None
        if cursors is not None and cursors[0] != self._last_cursor and \
                now - self._cursor_told_at >= CURSOR_INTERVAL_S:
            self._last_cursor, self._cursor_told_at = cursors[0], now
            self.cursorMoved.emit(cursors[0])

    def readout_rows(self, t0: float | None = None, t1: float | None = None) -> list[str]:
        if t0 is None and (window := self.visible_window()) is not None:
            t0, t1 = window
        cursors = self.cursor_positions() if self.cursors_on else None
        return [text for _path, text in readout.readout_table(
            self.store, self.state, cursors, t0, t1, self.column_stats.statistics)]
