"""The Plots dock's exports: CSV of the samples, PNG or SVG of the plots as on screen.

A mixin of ``PlotPanel`` (kept apart so the panel stays about drawing): it uses the panel's
store, state, views and message signal.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from PySide6.QtWidgets import QWidget

from workbench.plots import readout

from .plot_export import ask_csv_export, ask_image_export, save_png, save_svg


class PlotExports:
    store: Any
    state: Any
    views: list[Any]
    tabs: QWidget
    splitter: QWidget
    message: Any

    def visible_window(self) -> tuple[float, float] | None:
        raise NotImplementedError

    # ----- export -----
    def export_csv(self, path: str | Path, *, visible_only: bool = True) -> int:
        window = self.visible_window() if visible_only else None
        return readout.export_csv(path, self.store, self.state, window)

    def _shown_plots(self) -> QWidget:
        return self.tabs if self.state.arrangement == "tabbed" else self.splitter

    def export_png(self, path: str | Path) -> bool:
        return save_png(self._shown_plots(), path)

    def export_svg(self, path: str | Path) -> None:
        save_svg(self._shown_plots(), path, "Firmware Workbench plots")

    def _export_csv_dialog(self) -> None:
        chosen = ask_csv_export(self)  # type: ignore[arg-type]
        if chosen is not None:
            path, visible_only = chosen
            rows = self.export_csv(path, visible_only=visible_only)
            self.message.emit(f"{rows} rows written to {path}")

    def _export_image_dialog(self) -> None:
        path = ask_image_export(self)  # type: ignore[arg-type]
        if not path or not self.views:
            return
        if path.lower().endswith(".svg"):
            self.export_svg(path)
        else:
            self.export_png(path)
        self.message.emit(f"plot written to {path}")
