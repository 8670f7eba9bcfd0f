"""The Plots dock: live pyqtgraph plots fed from the sample store by a GUI timer. Variables
dropped on a plot become curves of it; dropped on the area below the plots they make a new plot
(a struct or array adds its numeric leaves; a big one's curves come a few per turn of the
event loop, ``CurveFeed``). Plots are stacked with a linked time axis or tabbed; each curve
has a colour, visibility, scale and offset (double-click its legend row: ``CurveDialog``).
The timer (``FRAME_HZ``) redraws only when the store has new samples, only
the plots on screen, and only the visible time window, reduced on the ring buffers in place to
min/max columns of the plot's pixel width (``decimate``), so a long history costs no drawing
time; the value axis follows the data with hysteresis (``follow_range``) so its ticks are not
rebuilt every frame, and the statistics read-out is refreshed a few times a second, as fast as
anyone reads it. In a stack only the lowest time axis carries labels. Pause freezes the view
while the buffers keep filling; dragging or zooming a plot pauses too. A/B cursors give Δt, Δy
and statistics between them; otherwise statistics cover the visible window. XY plots draw
curves against one X variable. A trigger (level and edge on one curve) pauses the view on a
capture window with pre-trigger history. The plots' state is a ``PlotsState`` (Qt-free) so the
session file keeps it.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

from PySide6.QtCore import Qt, QTimer, Signal
from PySide6.QtWidgets import QLabel, QSplitter, QTabWidget, QVBoxLayout, QWidget

from workbench.acquire.buffers import SampleStore
from workbench.acquire.session import Session
from workbench.plots import readout
from workbench.plots.plot_model import CurveState, PlotsState, PlotState

from .curve_dialog import CurveDialog
from .curve_feed import CurveFeed
from .frame_pacer import FRAME_HZ as FRAME_HZ  # where the benches and tests look for it
from .frame_pacer import FramePacer
from .panel_cursors import PanelCursors
from .panel_exports import PlotExports
from .panel_rows import PlotRows
from .plot_controls import PlotToolBar, TriggerBar
from .plot_view import DropZone, PlotView
from .spare_view import SpareView

if TYPE_CHECKING:
    from workbench.gui.link_bridge import LinkBridge
    from workbench.model.link_worker import LinkInfo

READOUT_INTERVAL_S = 0.25  # statistics text: a few updates a second is all anyone reads
READOUT_ROWS = 10  # the plots keep the room; the table is a summary
DEFAULT_SPAN_S = 10.0


class PlotPanel(PlotRows, PlotExports, PanelCursors, QWidget):
    message = Signal(str)
    curve_menu_requested = Signal(object, str, object)  # see PlotRows
    view_class: type[PlotView] = PlotView  # what each plot is

    def __init__(self, bridge: LinkBridge | None = None, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.bridge = bridge
        self.connection = bridge.connection if bridge is not None else None
        self.state = PlotsState()
        self.store = SampleStore()  # the connection's acquisition fills it
        self.acquiring = False  # a session to acquire from (the link may be down meanwhile)
        self.session = None
        self.program = None
        self.views: list[PlotView] = []
        self.paused = False
        self.span_s = DEFAULT_SPAN_S
        self.cursors_on = False
        self.cursor_fractions = [0.25, 0.75]  # where A and B sit in the window while running
        self.trigger_armed_at: float | None = None
        self._drawn_generation = -1
        self.drawn_paths: set[str] = set()  # the curves that showed samples at the last frame
        self._readout_at = 0.0
        self.curve_dialog: CurveDialog | None = None
        self.spare = SpareView(self.view_class)  # the next new plot, built while the window is idle
        self.feed = CurveFeed(self._curves_added)  # a big drop's curves, a few per event
        self._build()
        self.timer = QTimer(self)
        self.pacer = FramePacer(self.timer)  # FRAME_HZ, less when frames cost too much
        self.timer.timeout.connect(self.refresh)
        self.timer.start()
        if bridge is not None:
            bridge.connected.connect(self._connected)

    # ----- construction -----
    def _build(self) -> None:
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        bar = PlotToolBar(self, self.state.history_s)
        self.pause_action, self.cursor_action = bar.pause_action, bar.cursor_action
        self.tabbed_action, self.history = bar.tabbed_action, bar.history
        bar.pause_action.toggled.connect(self.set_paused)
        bar.auto_action.triggered.connect(self.autoscale)
        bar.tabbed_action.toggled.connect(
            lambda on: self.set_arrangement("tabbed" if on else "stacked"))
        bar.cursor_action.toggled.connect(self.set_cursors)
        bar.xy_action.triggered.connect(lambda: self.add_plot([], xy=True))
        bar.csv_action.triggered.connect(self._export_csv_dialog)
        bar.image_action.triggered.connect(self._export_image_dialog)
        bar.clear_action.triggered.connect(self.clear_plots)
        self.history.editingFinished.connect(lambda: self.set_history(self.history.value()))
        layout.addWidget(bar)

        self.trigger = TriggerBar()
        self.trigger_channel, self.trigger_level = self.trigger.channel, self.trigger.level
        self.trigger_edge, self.trigger_pre = self.trigger.edge, self.trigger.pre
        self.trigger_button = self.trigger.arm_box
        self.trigger_button.toggled.connect(self.arm_trigger)
        layout.addLayout(self.trigger)

        self.splitter = QSplitter(Qt.Orientation.Vertical)
        self.tabs = QTabWidget()
        self.tabs.setVisible(False)
        self.tabs.currentChanged.connect(self._tab_changed)
        layout.addWidget(self.splitter, 1)
        layout.addWidget(self.tabs, 1)
        self.drop_zone = DropZone()
        self.drop_zone.dropped.connect(lambda paths: self.add_plot(paths))
        layout.addWidget(self.drop_zone)
        self.readout = QLabel("")
        self.readout.setTextInteractionFlags(Qt.TextInteractionFlag.TextSelectableByMouse)
        self.readout.setStyleSheet("font-family: monospace; font-size: 9pt;")
        self.readout.setWordWrap(False)
        self._build_row_menu()
        self.readout.setMaximumHeight(self.readout.fontMetrics().lineSpacing() * READOUT_ROWS + 4)
        layout.addWidget(self.readout)
        self.status = QLabel("not connected")
        layout.addWidget(self.status)

    # ----- connection -----
    def _connected(self, info: LinkInfo) -> None:
        self.set_session(info.session)

    def set_session(self, session: Session | None) -> None:
        self.session = session
        self.program = session.program if session is not None else None
        self.acquiring = session is not None and self.connection is not None
        if session is None:
            if self.connection is not None:
                self.connection.stop_plots()
            self.status.setText("no program: plots wait for a connection with an ELF")
            return
        self.spare.prepare()  # a program to plot from: the first drop comes soon
        self.reacquire()

    @property
    def acquisition_mode(self) -> str | None:
        """How the plots acquire: ``"stream"``, ``"poll"``, or ``None`` (not yet)."""
        return self.connection.plot_mode if self.connection is not None else None

    def reacquire(self) -> None:
        """Tell the connection's acquisition what the plots now show."""
        if not self.acquiring or self.connection is None:
            return
        specs = self.state.channel_specs()

        def done(mode: object, error: BaseException | None) -> None:
            if error is not None:
                self.status.setText(f"acquisition: {error}")
                self.message.emit(f"plots: {error}")
            else:
                self.status.setText(f"{mode}: {len(specs)} variable(s)")

        self.connection.configure_plots(self.store, specs, self.state.history_s, done)

    # ----- plots -----
    def expand(self, paths: list[str]) -> list[str]:
        """Paths with structs and arrays replaced by their numeric leaves."""
        if self.program is None:
            return paths
        result, errors = readout.leaf_paths(self.program, paths)
        for error in errors:
            self.message.emit(error)
        return result

    def add_plot(self, paths: list[str], *, xy: bool = False) -> PlotView:
        """A new plot of ``paths``; its curves come through the feed (``curves_pending``)."""
        plot = PlotState(xy=xy)
        paths = self.expand(paths)
        self.state.plots.append(plot)
        view = self._make_view(plot)  # made empty: the curves come a slice at a time
        self.state.add_curves(plot, paths)
        self.feed.rebuild(view)
        self._refresh_trigger_channels()
        self._place_views()
        self.reacquire()
        return view

    def add_to_plot(self, view: PlotView, paths: list[str]) -> None:
        self.state.add_curves(view.state, self.expand(paths))
        self.feed.rebuild(view)
        self._refresh_trigger_channels()
        self.reacquire()

    def curves_pending(self, view: PlotView | None = None) -> bool:
        """Curves of a drop still to be added (to ``view``, or to any plot)."""
        return self.feed.busy(view)

    def _curves_added(self, _view: PlotView) -> None:
        self._drawn_generation = -1  # the next frame gives the new curves their data

    def _make_view(self, plot: PlotState) -> PlotView:
        view = self.spare.take(plot)
        if not plot.xy:  # the live window's span from the start, not pyqtgraph's unit range
            t1 = self.store.last_time() or 0.0
            view.setXRange(t1 - self.span_s, t1, padding=0)
        view.dropped.connect(self.add_to_plot)
        view.interacted.connect(lambda _v: self.pause_action.setChecked(True))
        view.legend_double_clicked.connect(self.edit_curve)
        view.legend_menu_requested.connect(self.curve_menu_requested)
        for line in view.cursors:
            line.sigPositionChanged.connect(self._cursor_moved)
            line.sigDragged.connect(self._cursor_dragged)
        self.views.append(view)
        self._refresh_trigger_channels()
        return view

    def _place_views(self) -> None:
        tabbed = self.state.arrangement == "tabbed"
        self.tabs.clear()
        time_views = [v for v in self.views if not v.state.xy]
        for i, view in enumerate(self.views):
            if tabbed:
                self.tabs.addTab(view, "XY" if view.state.xy else f"Plot {i + 1}")
            else:
                self.splitter.addWidget(view)
            if not view.state.xy:
                view.setXLink(time_views[0] if view is not time_views[0] else None)
            if self.cursors_on and not view.state.xy:
                for line in view.cursors:
                    if line.scene() is None:
                        view.addItem(line)
        # A stack shares one time axis: labels on the lowest only leave the room to the curves.
        for view in time_views:
            labelled = tabbed or view is time_views[-1]
            axis = view.getAxis("bottom")
            axis.setStyle(showValues=labelled)
            axis.showLabel(labelled)
        self.splitter.setVisible(not tabbed)
        self.tabs.setVisible(tabbed)
        self.drop_zone.setMinimumHeight(34 if self.views else 120)

    def _tab_changed(self, _index: int) -> None:
        self._redraw_now()  # hidden tabs are not drawn: the one coming into view needs its curves

    def clear_plots(self) -> None:
        for view in self.views:
            self.feed.forget(view)
            view.setParent(None)
            view.deleteLater()
        self.views = []
        self.state.plots = []
        self._place_views()
        self._refresh_trigger_channels()
        self.reacquire()

    def set_arrangement(self, arrangement: str) -> None:
        self.state.arrangement = arrangement
        self.tabbed_action.blockSignals(True)
        self.tabbed_action.setChecked(arrangement == "tabbed")
        self.tabbed_action.blockSignals(False)
        self._place_views()

    def set_history(self, seconds: float) -> None:
        self.state.history_s = float(seconds)
        self.history.setValue(seconds)
        self.reacquire()

    def set_paused(self, paused: bool) -> None:
        self.paused = paused
        if self.pause_action.isChecked() != paused:
            self.pause_action.setChecked(paused)
        if paused:
            self._update_readout()  # the frozen view's figures at once, not at the next tick
        if not paused:
            self._keep_cursor_fractions()
            self._drawn_generation = -1

    def autoscale(self) -> None:
        for view in self.views:
            if view.state.xy:
                view.enableAutoRange(axis="y")
                view.enableAutoRange(axis="x")
            else:
                view.follow_y = view.refit_y = True
        self._redraw_now()

    def _window_or_latest(self) -> tuple[float, float]:
        window = self.visible_window()
        if window is not None and window[1] > window[0]:
            return window
        t1 = self.store.last_time() or 0.0
        return t1 - self.span_s, t1

    # ----- legend: colour, visibility, scale, offset -----
    def edit_curve(self, view: PlotView, path: str) -> CurveDialog:
        """Open the settings of one curve (non-modal: the plots run on behind it)."""
        curve = next(c for c in view.state.curves if c.path == path)
        if self.curve_dialog is not None:
            self.curve_dialog.close()
        dialog = CurveDialog(curve, self)
        dialog.accepted_curve.connect(lambda edited: self._apply_curve(view, curve, edited))
        dialog.remove_requested.connect(lambda: self._remove_curve(view, curve))
        dialog.finished.connect(dialog.deleteLater)
        self.curve_dialog = dialog
        dialog.open()
        return dialog

    def _apply_curve(self, view: PlotView, curve: CurveState, edited: CurveState) -> None:
        if curve not in view.state.curves:
            return  # removed meanwhile (plots cleared): nothing to apply to
        curve.color, curve.visible = edited.color, edited.visible
        curve.scale, curve.offset = edited.scale, edited.offset
        self.feed.rebuild(view)
        self._redraw_now()

    def _remove_curve(self, view: PlotView, curve: CurveState) -> None:
        if curve in view.state.curves:
            view.state.curves.remove(curve)
            self.feed.rebuild(view)
            self._refresh_trigger_channels()
            self.reacquire()
            self._redraw_now()

    def _redraw_now(self) -> None:
        """Draw the current window now, also when paused (after a change of what is shown)."""
        self._drawn_generation = -1
        window = self.visible_window()
        if window is not None and window[1] > window[0]:
            self._draw(*window)
            self._update_readout(*window)

    # ----- trigger -----
    def _refresh_trigger_channels(self) -> None:
        self.trigger.set_channels(readout.plotted_paths(self.state))

    def arm_trigger(self, on: bool) -> None:
        self.trigger_armed_at = (self.store.last_time() or 0.0) if on else None
        if on:
            self.set_paused(False)

    def _check_trigger(self, t_end: float) -> None:
        if self.trigger_armed_at is None:
            return
        capture = self.trigger.capture(self.store, self.trigger_armed_at, t_end, self.span_s)
        if capture is None:
            return
        self.trigger_button.setChecked(False)
        self.set_paused(True)
        self._draw(capture.t0, capture.t1)
        for view in self.views:
            if not view.state.xy:
                view.setXRange(capture.t0, capture.t1, padding=0)
        self._update_readout(capture.t0, capture.t1)
        self.message.emit(f"triggered at t = {capture.hit:.3f} s on "
                          f"{self.trigger_channel.currentText()}")

    # ----- drawing -----
    def visible_window(self) -> tuple[float, float] | None:
        for view in self.views:
            if not view.state.xy:
                x0, x1 = view.getViewBox().viewRange()[0]
                return float(x0), float(x1)
        return None

    def refresh(self) -> None:
        if self.acquiring:
            self._update_status()
        if self.paused or not self.views:
            return
        t_end = self.store.last_time()
        if t_end is None or self.store.generation == self._drawn_generation:
            return
        self._drawn_generation = self.store.generation
        window = self.visible_window()
        if window is not None and window[1] > window[0]:
            self.span_s = min(max(window[1] - window[0], 0.05), self.state.history_s)
        self._check_trigger(t_end)
        if self.paused:
            return
        t0 = t_end - self.span_s
        self.pacer.pace(self.views)
        self.pacer.timed(self._draw, t0, t_end)
        for view in self.views:
            if not view.state.xy:
                view.setXRange(t0, t_end, padding=0)
                break  # the others are linked
        self._ride_cursors(t0, t_end)
        self._settle_transforms()
        now = time.monotonic()
        if now - self._readout_at >= READOUT_INTERVAL_S:
            self._readout_at = now
            self._update_readout(t0, t_end)

    def _draw(self, t0: float, t1: float) -> None:
        """Give every curve on screen its data for [t0, t1]; plots off screen are skipped."""
        drawn: set[str] = set()
        for view in self.views:
            if view.shown():
                drawn |= view.draw(self.store, t0, t1)
        self.drawn_paths = drawn

    def _settle_transforms(self) -> None:
        # pyqtgraph applies a range change to the view's transform when it paints, and that
        # change schedules a second paint of every plot; applying it now paints each once.
        for view in self.views:
            if view.shown():
                view.getViewBox().updateMatrix()

    def _update_status(self) -> None:
        stats = self.connection.plot_stats() if self.connection is not None else None
        if stats is None:
            return
        text = readout.status_text(stats, self.paused)
        # The acquisition's count is what the link delivers; what a user sees is the curves
        # drawn: say so when some of them show nothing (hidden tabs are not counted).
        # (Curves of a drop still being added are not counted either.)
        shown = {c.path for v in self.views if v.shown() for c in v.state.curves
                 if c.visible and c.path in v.items}
        missing = sorted(shown - self.drawn_paths)
        if missing and not self.paused:
            text += f"; {len(shown) - len(missing)} of {len(shown)} curve(s) drawn, no " \
                    f"samples for {', '.join(missing[:3])}{' …' if len(missing) > 3 else ''}"
        self.status.setText(text)

    def readout_rows(self, t0: float | None = None, t1: float | None = None) -> list[str]:
        """Statistics of every curve: between the cursors when shown, else over [t0, t1]."""
        cursors = self.cursor_positions() if self.cursors_on else None
        return readout.readout_rows(self.store, self.state, cursors, t0, t1)

    def _update_readout(self, t0: float | None = None, t1: float | None = None) -> None:
        if t0 is None:
            window = self.visible_window()
            if window is not None:
                t0, t1 = window
        cursors = self.cursor_positions() if self.cursors_on else None
        table = readout.readout_table(self.store, self.state, cursors, t0, t1)[:READOUT_ROWS]
        self.readout_paths = [path for path, _text in table]
        self.readout.setText("\n".join(text for _path, text in table))

    # ----- session -----
    def settings(self) -> dict[str, Any]:
        return self.state.to_json()

    def restore(self, data: dict[str, Any]) -> None:
        """Replace the plots by saved ones; ``ValueError`` (nothing changed) if bad."""
        state = PlotsState.from_json(data)
        self.clear_plots()
        self.state = state
        self.history.setValue(state.history_s)
        for plot in state.plots:
            self._make_view(plot)
        self.set_arrangement(state.arrangement)
        self.set_cursors(state.cursors)
        self.reacquire()

    def shutdown(self) -> None:
        self.timer.stop()
        self.feed.stop()
        self.spare.discard()
        if self.connection is not None:
            self.connection.stop_plots(now=True)

