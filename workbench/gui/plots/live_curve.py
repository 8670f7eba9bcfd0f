"""A pyqtgraph curve for data that arrives already decimated, with its bounds known.

pyqtgraph recomputes a curve's data bounds (a NaN-aware min and max over its points) every
time the view scrolls, since a range change invalidates them, and checks every point for
NaN before building the path. A live plot scrolls every frame, and the caller has just
reduced the data to pixel columns, so ``LiveCurve.show`` checks finiteness once on those few
points (drawing a line with gaps only when there is a NaN or infinity) and remembers the
bounds of what it shows, which ``dataBounds`` then answers without touching the data.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pyqtgraph as pg

Bounds = tuple[tuple[float, float], tuple[float, float]]  # (x min, x max), (y min, y max)


class LiveCurve(pg.PlotCurveItem):
    def __init__(self, **options: Any) -> None:
        self._known: Bounds | None = None  # set first: the base constructor calls setData
        self._pending: Bounds | None = None
        super().__init__(skipFiniteCheck=True, **options)

    def show_data(self, x: np.ndarray, y: np.ndarray, *, sorted_x: bool = True) -> np.ndarray:
        """Show ``y`` against ``x``; returns the finite values of ``y`` (for the value axis).

        ``sorted_x`` (times) lets the x bounds be read off the ends instead of searched.
        """
        finite_y = np.isfinite(y)
        finite_x = np.isfinite(x)
        all_x = bool(finite_x.all())
        if finite_y.all() and all_x:
            shown_y = y
            connect = "all"
        else:
            shown_y = y[finite_y]
            connect = "finite"  # a NaN or infinity breaks the line there
        if len(shown_y) and all_x:
            xs = (float(x[0]), float(x[-1])) if sorted_x else (float(x.min()), float(x.max()))
            self._pending = (xs, (float(shown_y.min()), float(shown_y.max())))
        self.setData(x, y, connect=connect)
        return shown_y

    def setData(self, *args: Any, **kwargs: Any) -> None:
        # Bounds are known only for data given through show_data; any other call forgets them.
        self._known, self._pending = self._pending, None
        super().setData(*args, **kwargs)

    def dataBounds(self, ax: int, frac: float = 1.0, orthoRange: Any = None) -> Any:
        if self._known is None or frac < 1.0 or orthoRange is not None or ax not in (0, 1):
            return super().dataBounds(ax, frac, orthoRange)
        return self._known[ax]
