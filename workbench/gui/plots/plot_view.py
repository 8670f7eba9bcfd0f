"""One plot of the Plots dock and the drop area below the plots.

``PlotView`` is a pyqtgraph plot of one ``PlotState``: one ``LiveCurve`` per curve, A/B cursor
lines, a legend spread over as many columns as it takes to fit the plot's height (a
double-click on a row asks the dock to edit that curve, a right click asks for its menu), and
variables dropped on it become its curves. Zooming or panning it by hand stops its value
axis from following the data and tells the dock (which pauses). What a moving window costs
per frame besides its curves is kept down: the stacked time axes share their ticks
(``SharedTicksAxis``), the cursor labels (``CursorLabel``) and the legend's rows are drawn
from pixmap caches. ``DropZone`` is the empty
area below: a drop there makes a new plot.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Iterator
from typing import TYPE_CHECKING, Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import Qt, Signal
from PySide6.QtGui import (
    QContextMenuEvent,
    QDragEnterEvent,
    QDragMoveEvent,
    QDropEvent,
    QMouseEvent,
)
from PySide6.QtWidgets import QGraphicsItem, QLabel, QWidget

from workbench.acquire.buffers import SampleStore
from workbench.gui.var_mime import accept_paths_drag, take_dropped_paths
from workbench.plots.follow_range import follow_range
from workbench.plots.plot_model import CurveState, PlotState
from workbench.plots.readout import xy_points

from .live_curve import LiveCurve

if TYPE_CHECKING:
    from .spare_view import ViewParts

LEGEND_OFFSET_PX = 5  # from the plot's top-left corner
CURSORS = (("#aa0000", "A"), ("#0000aa", "B"))  # colour and name of each A/B cursor line

pg.setConfigOptions(antialias=False, background="w", foreground="k")


class BatchLegend(pg.LegendItem):
    """A legend that can take many rows in one go: pyqtgraph's sizes the legend anew for
    every row added (each sizing walks every row and re-anchors the legend), so a drop of
    thirty curves cost the GUI thread thirty sizings; ``held`` sizes it once at the end."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        self._held = 0  # set first: the base constructor sizes the legend
        super().__init__(*args, **kwargs)

    @contextlib.contextmanager
    def held(self) -> Iterator[None]:
        self.hold()
        try:
            yield
        finally:
            self.release()

    def hold(self) -> None:
        """No sizing until the matching ``release`` (which sizes the legend once)."""
        self._held += 1

    def release(self) -> None:
        self._held -= 1
        if not self._held:
            self.updateSize()

    def updateSize(self) -> None:
        if not self._held:
            super().updateSize()


class SharedTicksAxis(pg.AxisItem):
    """An axis whose tick values are worked out once for all the axes that ask for the same:
    the stacked plots share one time axis, so every frame of a moving window asked
    pyqtgraph for the same ticks once per plot (a search for their spacing and a
    deduplication of each level against the ones before). The answer depends only on
    what the key holds; a copy is handed out, so no axis sees another's changes."""

    _last: tuple[tuple[Any, ...], list[tuple[float, list[float]]]] | None = None

    def tickValues(self, minVal: float, maxVal: float, size: float) -> Any:
        key = (minVal, maxVal, size, self.scale, self.logMode, self._tickDensity,
               repr(self._tickSpacing), self.style["maxTickLevel"], type(self))
        last = SharedTicksAxis._last
        if last is None or last[0] != key:
            last = SharedTicksAxis._last = (key, super().tickValues(minVal, maxVal, size))
        return [(spacing, list(values)) for spacing, values in last[1]]


class CursorLabel(pg.InfLineLabel):
    """A cursor line's name tag, cheaper to move: the text is drawn once into a pixmap that
    is blitted as the line moves (its transform only translates), and the transform that keeps
    the text upright is worked out again only when the line's scale or rotation changed
    (pyqtgraph redoes it whenever the line moved; the result ignores translation anyway)."""

    def __init__(self, line: pg.InfiniteLine, **options: Any) -> None:
        super().__init__(line, **options)
        self.textItem.setCacheMode(QGraphicsItem.CacheMode.DeviceCoordinateCache)
        self._last_linear: tuple[float, ...] | None = None

    def updateTransform(self, force: bool = False) -> None:
        parent = self.parentItem()
        if not force and parent is not None and self._lastTransform is not None:
            t = parent.sceneTransform()
            linear = (t.m11(), t.m12(), t.m13(), t.m21(), t.m22(), t.m23(), t.m33())
            if linear == self._last_linear:
                return
            self._last_linear = linear
        super().updateTransform(force)


def cursor_line(color: str, name: str) -> pg.InfiniteLine:
    """A movable vertical cursor line named ``name`` near the top of the plot."""
    line = pg.InfiniteLine(angle=90, movable=True, pen=pg.mkPen(color, width=1.5))
    line.label = CursorLabel(line, text=name, position=0.95, color=color,
                             fill=(255, 255, 255, 220))
    return line


class PlotView(pg.PlotWidget):
    """One plot; accepts dropped variables."""

    dropped = Signal(object, list)  # PlotView, paths
    interacted = Signal(object)
    legend_double_clicked = Signal(object, str)  # PlotView, path of the curve
    legend_menu_requested = Signal(object, str, object)  # PlotView, path, global QPoint
    curve_class: type[LiveCurve] = LiveCurve  # what each curve is drawn with

    def __init__(self, state: PlotState, parent: QWidget | None = None,
                 parts: ViewParts | None = None) -> None:
        """``parts``: the plot item, legend and cursors built ahead (``SpareView``)."""
        if parts is None:
            super().__init__(parent, axisItems={"bottom": SharedTicksAxis("bottom")})
        else:
            super().__init__(parent, plotItem=parts.plot_item)
        self.state = state
        self.setAcceptDrops(True)
        self.showGrid(x=True, y=True, alpha=0.25)
        self.legend = self.make_legend() if parts is None else parts.legend
        self.legend.setParentItem(self.getViewBox())
        self.getPlotItem().legend = self.legend  # what addLegend does, with our legend
        self.items: dict[str, LiveCurve] = {}
        self.paint_s = 0.0  # GUI-thread time spent painting, summed until the dock reads it
        self.follow_y = True  # the value axis follows the data until the user zooms or pans
        self.refit_y = False  # fit the value axis to the data next frame, however it fits now
        self.cursors = self.make_cursors() if parts is None else parts.cursors
        if not state.xy:
            self.setLabel("bottom", "target time", units="s")
        # Values as they are: an automatic SI prefix rewrites the axis labels on every range
        # change (a cost per frame) and turns an XY plot's label into "x (x0.001)".
        for side in ("bottom", "left", "top", "right"):  # hidden ones follow the range too
            self.getAxis(side).enableAutoSIPrefix(False)
        self.getViewBox().sigRangeChangedManually.connect(self._changed_by_hand)
        if not state.xy:
            self.getViewBox().disableAutoRange(axis="y")  # follow_range does it, more cheaply
        self.rebuild()

    @staticmethod
    def make_legend() -> BatchLegend:
        return BatchLegend(offset=(LEGEND_OFFSET_PX, LEGEND_OFFSET_PX), brush=(255, 255, 255, 200))

    @staticmethod
    def make_cursor(color: str, name: str) -> pg.InfiniteLine:
        return cursor_line(color, name)

    @classmethod
    def make_cursors(cls) -> list[pg.InfiniteLine]:
        return [cls.make_cursor(color, name) for color, name in CURSORS]

    def draw(self, store: SampleStore, t0: float, t1: float) -> set[str]:
        """Show the samples of [t0, t1]: reduced to the plot's pixel columns, the value axis
        following them (an XY plot: each curve against the X variable). Returns the paths
        of the curves that show samples."""
        if self.state.xy:
            self._draw_xy(store, t0, t1)
            return {c.path for c in self.state.curves if store.count(c.path)}
        drawn: set[str] = set()
        box = self.getViewBox()
        if box.autoRangeEnabled()[1]:  # pyqtgraph's own "A" button or menu: ours instead
            box.disableAutoRange(axis="y")
            self.follow_y = self.refit_y = True
        columns = max(100, int(box.width()))
        lo, hi = np.inf, -np.inf
        for curve in self.state.curves:
            item = self.items.get(curve.path)
            if item is None or not curve.visible:
                continue
            t, v = store.decimated(curve.path, t0, t1, columns)
            if curve.scale != 1.0 or curve.offset != 0.0:
                v = v * curve.scale + curve.offset
            finite = item.show_data(t, v)
            if finite.size:
                drawn.add(curve.path)
                lo, hi = min(lo, float(finite.min())), max(hi, float(finite.max()))
        if self.follow_y and lo <= hi:
            current = None if self.refit_y else box.viewRange()[1]
            self.refit_y = False
            fitted = follow_range(current, lo, hi)
            if fitted is not None:
                self.setYRange(*fitted, padding=0)
        return drawn

    def _draw_xy(self, store: SampleStore, t0: float, t1: float) -> None:
        if self.state.x_path is None:
            return
        for curve in self.state.curves:
            item = self.items.get(curve.path)
            if item is None or not curve.visible:
                continue
            points = xy_points(store, self.state.x_path, curve, t0, t1)
            if points is not None:
                item.show_data(*points, sorted_x=False)

    # ----- A/B cursors -----
    def show_cursors(self, times: list[float] | None) -> None:
        """Show the cursor lines at ``times`` (A, B), or take them away (``None``)."""
        for k, line in enumerate(self.cursors):
            if times is None:
                if line.scene() is not None:
                    self.removeItem(line)
                continue
            if line.scene() is None:
                self.addItem(line)
            line.setValue(times[k])

    def place_cursors(self, times: list[float], *, quiet: bool = False) -> None:
        """Move A and B to ``times``; ``quiet``: without reporting the move."""
        for line, at in zip(self.cursors, times, strict=True):
            line.blockSignals(quiet)
            line.setValue(at)
            line.blockSignals(False)

    def follow_cursor(self, moved: pg.InfiniteLine) -> None:
        """Put this plot's cursor of the same name (A or B) where ``moved`` now is."""
        for own in self.cursors:
            if own is not moved and own.label.format == moved.label.format \
                    and own.value() != moved.value():
                own.blockSignals(True)
                own.setValue(moved.value())
                own.blockSignals(False)

    def _changed_by_hand(self, *_: object) -> None:
        self.follow_y = False
        self.interacted.emit(self)

    def shown(self) -> bool:
        """On screen: not in a hidden tab, not collapsed to nothing by the splitter."""
        # Not visibleRegion(): it stays empty on platforms that do not expose windows (offscreen).
        return self.isVisible() and self.width() > 0 and self.height() > 0

    def rebuild(self, limit: int | None = None) -> bool:
        """Match the curves to the state: new ones added, gone ones removed, the others kept
        with their pen, label and visibility brought up to date. Only what changed is touched:
        every curve added or removed re-lays out the legend, so dropping one variable on a
        plot of thirty used to cost the GUI thread thirty removals and thirty additions.
        ``limit``: add at most that many new curves, the rest at a later call (``CurveFeed``
        spreads a big drop over turns of the event loop); returns whether all are there."""
        wanted = [curve.path for curve in self.state.curves]
        kept = [path for path in self.items if path in wanted]
        if kept != [path for path in wanted if path in self.items]:
            kept = []  # the order changed: the legend must follow it, so start again
        items: dict[str, LiveCurve] = {}
        with self.legend.held():  # the legend sized once, not once per row added or removed
            for path in [p for p in self.items if p not in kept]:
                self.removeItem(self.items.pop(path))
            rows = {id(sample.item): (sample, label) for sample, label in self.legend.items}
            done = self._match_items(rows, items, limit)
            self.items = items
            cache = QGraphicsItem.CacheMode.DeviceCoordinateCache
            for sample, label in self.legend.items:
                # Drawn into a pixmap once, blitted at every frame after (a row changes
                # only when its curve's pen or label does, and that repaints it anew):
                # text through its document and a pen sample per curve, each frame, were
                # a millisecond or two of a moving window's frame.
                sample.setCacheMode(cache)
                label.item.setCacheMode(cache)
            if self.state.xy:
                self.setLabel("bottom", self.state.x_path or "drop the X variable first")
            if done:  # the legend laid out once, when its last row is there
                self.fit_legend()
        return done

    def adopt(self, state: PlotState) -> None:
        """Become the plot of ``state`` (a time plot; this one was built empty, ahead)."""
        self.state = state
        self.rebuild()

    def _match_items(self, rows: dict[int, Any], items: dict[str, LiveCurve],
                     limit: int | None) -> bool:
        room = len(self.state.curves) if limit is None else limit
        for curve in self.state.curves:
            item = self.items.get(curve.path)
            if item is None:
                if room <= 0:
                    continue  # a later call adds it
                room -= 1
                # Not PlotDataItem: its own downsampling and bounds bookkeeping would redo, per
                # frame, what the ring buffer's decimation already did.
                item = self.curve_class(pen=self._pen(curve), name=self._label(curve))
                self.addItem(item)
            else:
                self._update_item(item, curve, rows.get(id(item)))
            item.setVisible(curve.visible)
            items[curve.path] = item
        return len(items) == len(self.state.curves)

    @staticmethod
    def _pen(curve: CurveState) -> Any:
        return pg.mkPen(curve.color, width=1)  # wider pens are stroked, many times slower

    def _update_item(self, item: LiveCurve, curve: CurveState, row: Any) -> None:
        """A kept curve's pen and legend label after an edit of its colour, scale or offset."""
        pen = self._pen(curve)
        if item.opts["pen"] != pen:
            item.setPen(pen)
            if row is not None:
                row[0].update()  # the legend's sample is drawn with the item's pen
        name = self._label(curve)
        if item.opts.get("name") != name:
            item.opts["name"] = name
            if row is not None:
                row[1].setText(name)

    def fit_legend(self) -> None:
        """As many legend columns as it takes for every row to fit the plot's height: in a
        short plot of a stack, a one-column legend runs past the bottom edge and hides the
        entries there."""
        legend = self.__dict__.get("legend")  # None while the base class is being built
        if legend is None or not legend.items or self.__dict__.get("plotItem") is None:
            return  # (no plot item: closed, and its viewport being taken away)
        items = legend.items
        row_px = max(max(label.boundingRect().height(), sample.boundingRect().height())
                     for sample, label in items)
        left, top, right, bottom = legend.layout.getContentsMargins()
        room_px = (self.getViewBox().sceneBoundingRect().height() - LEGEND_OFFSET_PX - top
                   - bottom)
        rows = max(1, int(room_px // max(row_px, 1.0)))
        # No more columns than the width takes, though: then the bottom rows overflow instead.
        column_px = max(sample.boundingRect().width() + label.boundingRect().width()
                        for sample, label in items) + max(legend.layout.horizontalSpacing(), 0)
        width_px = self.getViewBox().sceneBoundingRect().width() - LEGEND_OFFSET_PX - left - right
        fit = max(1, int(width_px // max(column_px, 1.0)))
        legend.setColumnCount(max(1, min(math.ceil(len(items) / rows), fit)))

    def resizeEvent(self, event: Any) -> None:
        super().resizeEvent(event)
        self.fit_legend()

    def paintEvent(self, event: Any) -> None:
        started = time.perf_counter()
        super().paintEvent(event)
        self.paint_s += time.perf_counter() - started  # the dock paces its frames by it

    @staticmethod
    def _label(curve: CurveState) -> str:
        extra = f" ×{curve.scale:g}" if curve.scale != 1.0 else ""
        if curve.offset != 0.0:
            extra += f" {curve.offset:+g}"
        return curve.path + extra

    def legend_row_at(self, scene_pos: Any) -> str | None:
        """The path of the curve whose legend row (sample or label) is at ``scene_pos``."""
        for sample, label in self.legend.items:
            if label.sceneBoundingRect().contains(scene_pos) or \
                    sample.sceneBoundingRect().contains(scene_pos):
                return next((p for p, item in self.items.items() if item is sample.item), None)
        return None

    def mouseDoubleClickEvent(self, event: QMouseEvent) -> None:
        # Taken here, before the scene: there the legend grabs the double-click (it is
        # draggable) and pyqtgraph's click signal never reports it.
        path = self.legend_row_at(self.mapToScene(event.position().toPoint()))
        if path is None:
            super().mouseDoubleClickEvent(event)
            return
        event.accept()
        self.legend_double_clicked.emit(self, path)

    def _legend_right_click(self, event: QMouseEvent) -> bool:
        return event.button() == Qt.MouseButton.RightButton and self.legend_row_at(
            self.mapToScene(event.position().toPoint())) is not None

    def mousePressEvent(self, event: QMouseEvent) -> None:
        # A right button on a legend row is the curve's menu (the context-menu event that
        # follows opens it), not the plot area's: kept from the scene and its view box menu.
        if self._legend_right_click(event):
            event.accept()
            return
        super().mousePressEvent(event)

    def mouseReleaseEvent(self, event: QMouseEvent) -> None:
        if self._legend_right_click(event):
            event.accept()
            return
        super().mouseReleaseEvent(event)

    def contextMenuEvent(self, event: QContextMenuEvent) -> None:
        path = self.legend_row_at(self.mapToScene(event.pos()))
        if path is None:
            super().contextMenuEvent(event)
            return
        event.accept()
        self.legend_menu_requested.emit(self, path, event.globalPos())

    def dragEnterEvent(self, event: QDragEnterEvent) -> None:
        accept_paths_drag(event)

    def dragMoveEvent(self, event: QDragMoveEvent) -> None:
        accept_paths_drag(event)

    def dropEvent(self, event: QDropEvent) -> None:
        paths = take_dropped_paths(event)
        if paths:
            self.dropped.emit(self, paths)


class DropZone(QLabel):
    """The empty area below the plots: a drop here makes a new plot."""

    dropped = Signal(list)

    def __init__(self) -> None:
        super().__init__("Drop variables here for a new plot")
        self.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.setMinimumHeight(34)
        self.setStyleSheet("color: #777; border: 2px dashed #bbb; border-radius: 6px;")
        self.setAcceptDrops(True)

    def dragEnterEvent(self, event: QDragEnterEvent) -> None:
        accept_paths_drag(event)

    def dropEvent(self, event: QDropEvent) -> None:
        paths = take_dropped_paths(event)
        if paths:
            self.dropped.emit(paths)
