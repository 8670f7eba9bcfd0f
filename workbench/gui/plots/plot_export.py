"""Pictures of the plots: a PNG grab and an SVG drawing of a widget as it is on screen."""

from __future__ import annotations

from pathlib import Path

from PySide6.QtCore import QPoint
from PySide6.QtGui import QPainter
from PySide6.QtSvg import QSvgGenerator
from PySide6.QtWidgets import QWidget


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
