"""Pictures of the plots (a PNG grab and an SVG drawing of a widget as it is on screen) and
the file dialogs that ask where exports go."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QPoint
from PySide6.QtGui import QPainter
from PySide6.QtSvg import QSvgGenerator
from PySide6.QtWidgets import QFileDialog, QInputDialog, QWidget


def save_png(widget: QWidget, path: str | Path) -> bool:
    return widget.grab().save(str(path))


def save_svg(widget: QWidget, path: str | Path, title: str) -> None:
    # Qt's own SVG painter: pyqtgraph's SVGExporter cannot parse what Qt 6.12 writes.
    generator = QSvgGenerator()
    generator.setFileName(str(path))
    generator.setSize(widget.size())
    generator.setViewBox(widget.rect())
    generator.setTitle(title)
    painter = QPainter(generator)
    try:
        widget.render(painter, QPoint(0, 0))
    finally:
        painter.end()


def ask_csv_export(parent: QWidget) -> tuple[str, bool] | None:
    """The CSV file chosen and whether only the visible window goes in (else all history)."""
    path, _ = QFileDialog.getSaveFileName(parent, "Export CSV", "plot.csv", "CSV (*.csv)")
    if not path:
        return None
    data, ok = QInputDialog.getItem(parent, "Export CSV", "Data", [
        "visible window", "whole history"], 0, False)
    return (path, data == "visible window") if ok else None


def ask_image_export(parent: QWidget) -> str:
    """The PNG or SVG file chosen ("" when cancelled)."""
    path, _ = QFileDialog.getSaveFileName(parent, "Export plot", "plot.png",
                                          "PNG (*.png);;SVG (*.svg)")
    return path
