"""An offline plot whose curves repaint only the part of them a moved cursor uncovered.

Scrubbing a recording moves the cursor lines, and Qt repaints the strips they left and
entered, calling every curve under them to paint; ``PlotCurveItem`` strokes its whole path
each time, clipped to the strips: for a recording seen whole, where each pixel column is a
min/max bar from the bottom of the plot to the top, that is about a millisecond per curve,
32 curves per cursor step. ``StripCurve`` takes the rectangles of the paint's region (the
painter's system clip, mapped back to the item; the exposed rectangle alone is their
bounding box, most of the plot when cursors A and B are far apart) and, when they cover a
small part of the curve, strokes only the points inside them (plus one on either side, so
the line runs into each strip), found by a binary search on the sorted times: a cursor
step costs what the strips' width holds, not the whole curve. A full repaint (new data, a
pan, a zoom) draws as before. ``OfflineView`` is the ``PlotView`` that uses it; XY plots
(unsorted x) always draw whole. A frame that gave every curve new data repaints the whole
plot anyway, so for it the view is told so (``expect_full_repaint``) and Qt skips
working out the dirty region from every item's bounds (a few milliseconds a frame over
four plots); the next paint goes back to the minimal region the strips need.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyqtgraph as pg
from PySide6.QtCore import QRectF
from PySide6.QtGui import QPainterPath, QRegion
from PySide6.QtWidgets import QGraphicsItem, QGraphicsView

from workbench.gui.plots.live_curve import LiveCurve
from workbench.gui.plots.plot_view import PlotView

STRIP_SHARE = 0.5  # an exposed part wider than this share of the curve: draw it whole


class StripCurve(LiveCurve):
    def __init__(self, **options: Any) -> None:
        super().__init__(**options)
        self.setFlag(QGraphicsItem.GraphicsItemFlag.ItemUsesExtendedStyleOption, True)
        self.sorted_x = True  # times: the strip's points are found by binary search
        self.strip_paints = 0  # paints that drew a strip only (for tests)

    def show_data(self, x: np.ndarray, y: np.ndarray, *, sorted_x: bool = True) -> np.ndarray:
        self.sorted_x = sorted_x
        return super().show_data(x, y, sorted_x=sorted_x)

    def paint(self, p: Any, opt: Any, widget: Any) -> None:
        path = self._strip_path(self._exposed(p, opt)) if self.sorted_x else None
        if path is None:
            super().paint(p, opt, widget)
            return
        self.strip_paints += 1
        p.setRenderHint(p.RenderHint.Antialiasing, bool(self.opts["antialias"]))
        p.setPen(self.opts["pen"])
        p.drawPath(path)

    @staticmethod
    def _exposed(p: Any, opt: Any) -> list[tuple[float, float]]:
        """The x intervals (item coordinates) this paint must cover: each rectangle of the
        paint event's region (the painter's system clip, in device coordinates) mapped
        back, since the exposed rectangle alone is their bounding box (cursors A and B
        apart would make it most of the plot); that rectangle when there is no region."""
        area = opt.exposedRect
        engine = p.paintEngine()
        region = engine.systemClip() if engine is not None else QRegion()
        if region.rectCount() <= 1:  # one rectangle (a whole repaint): the exposed one
            return [] if area.isEmpty() else [(area.left(), area.right())]
        inverse, invertible = p.deviceTransform().inverted()
        if not invertible:
            return [] if area.isEmpty() else [(area.left(), area.right())]
        spans = sorted((r.left(), r.right()) for r in
                       (inverse.mapRect(QRectF(rect)).intersected(area) for rect in region)
                       if not r.isEmpty())
        merged: list[tuple[float, float]] = []
        for left, right in spans:
            if merged and left <= merged[-1][1]:
                merged[-1] = (merged[-1][0], max(merged[-1][1], right))
            else:
                merged.append((left, right))
        return merged

    def _strip_path(self, spans: list[tuple[float, float]]) -> QPainterPath | None:
        """The curve's points inside ``spans`` (and one either side of each) as one path;
        None when they are most of it (then it is drawn whole)."""
        x, y = self.xData, self.yData
        if x is None or len(x) < 2 or not spans:
            return None
        width = float(x[-1] - x[0])
        if width <= 0 or sum(b - a for a, b in spans) >= STRIP_SHARE * width:
            return None
        lefts = np.searchsorted(x, [a for a, _ in spans], "left") - 1
        rights = np.searchsorted(x, [b for _, b in spans], "right") + 1
        path = QPainterPath()
        for lo, hi in zip(np.maximum(lefts, 0), np.minimum(rights, len(x)), strict=True):
            if hi - lo >= 2:
                path.addPath(pg.arrayToQPath(x[lo:hi], y[lo:hi], connect=self.opts["connect"]))
        return path


class OfflineView(PlotView):
    curve_class = StripCurve

    def expect_full_repaint(self) -> None:
        """The next paint covers the whole plot (every curve has new data)."""
        self.setViewportUpdateMode(QGraphicsView.ViewportUpdateMode.FullViewportUpdate)

    def paintEvent(self, event: Any) -> None:
        super().paintEvent(event)
        minimal = QGraphicsView.ViewportUpdateMode.MinimalViewportUpdate
        if self.viewportUpdateMode() != minimal:
            self.setViewportUpdateMode(minimal)  # cursor steps: the strips only again
