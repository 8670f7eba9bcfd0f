"""The plot area's place in the layout until the plotting issue fills it.

It accepts the variable drag format and says plainly that plotting is not there yet, so the
default layout already has the thesis's shape and a dropped variable is not silently lost.
"""

from __future__ import annotations

from PySide6.QtCore import Qt
from PySide6.QtGui import QDragEnterEvent, QDropEvent
from PySide6.QtWidgets import QLabel, QVBoxLayout, QWidget

from .var_mime import PATHS_MIME, paths_from_mime


class PlotArea(QWidget):
    def __init__(self, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setAcceptDrops(True)
        self.label = QLabel("Plots\n\nPlotting is not built yet: variables dropped here\n"
                            "are listed, not plotted.")
        self.label.setAlignment(Qt.AlignmentFlag.AlignCenter)
        self.label.setStyleSheet("color: #777; border: 2px dashed #bbb; border-radius: 6px;")
        layout = QVBoxLayout(self)
        layout.addWidget(self.label)
        self.dropped: list[str] = []

    def dragEnterEvent(self, event: QDragEnterEvent) -> None:
        if event.mimeData().hasFormat(PATHS_MIME):
            event.acceptProposedAction()

    def dropEvent(self, event: QDropEvent) -> None:
        paths = paths_from_mime(event.mimeData())
        if paths:
            self.dropped.extend(p for p in paths if p not in self.dropped)
            shown = "\n".join(self.dropped[-8:])
            self.label.setText(f"Plots (not built yet)\n\nDropped for plotting:\n{shown}")
            event.acceptProposedAction()
