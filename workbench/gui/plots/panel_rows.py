"""The Plots dock's curves as rows a right click can name: which curve a statistics row
shows, and taking a curve off the plots.

A mixin of ``PlotPanel`` (kept apart so the panel stays about drawing). A right click on a
legend row (``PlotView``) or a statistics row is announced as ``curve_menu_requested(view or
None, path, global position)``; the window's row menus (``workbench.gui.row_menu``) answer it.
The statistics table names a long path by its end only, so the panel keeps the full path of
each row it shows in ``readout_paths``.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import Qt


class PlotRows:
    readout: Any
    readout_paths: list[str | None]
    views: list[Any]
    curve_menu_requested: Any

    def _remove_curve(self, view: Any, curve: Any) -> None:
        raise NotImplementedError

    def _build_row_menu(self) -> None:
        # Rows from the top, so that a height names a row whatever the label's height.
        self.readout.setAlignment(Qt.AlignmentFlag.AlignLeft | Qt.AlignmentFlag.AlignTop)
        self.readout.setContextMenuPolicy(Qt.ContextMenuPolicy.CustomContextMenu)
        self.readout.customContextMenuRequested.connect(self._readout_menu)
        self.readout_paths = []

    def readout_row_at(self, y: int) -> str | None:
        """The path of the curve whose statistics row is at height ``y`` of the table."""
        row = (y - self.readout.contentsRect().top()) // self.readout.fontMetrics().lineSpacing()
        return self.readout_paths[row] if 0 <= row < len(self.readout_paths) else None

    def _readout_menu(self, pos: Any) -> None:
        path = self.readout_row_at(pos.y())
        if path is not None:
            self.curve_menu_requested.emit(None, path, self.readout.mapToGlobal(pos))

    def remove_path(self, path: str, view: Any = None) -> None:
        """Take the curves of ``path`` off ``view`` (off every plot with ``None``)."""
        for each in [view] if view is not None else list(self.views):
            for curve in [c for c in each.state.curves if c.path == path]:
                self._remove_curve(each, curve)
