"""The Plots dock's controls: its tool bar and its trigger row.

``PlotToolBar`` holds the dock's actions (pause, autoscale, tabbed, cursors, new XY plot,
exports, clear) and the history box; the dock connects them. ``TriggerBar`` holds the
trigger widgets (channel, level, edge, pre-trigger share, arm box) and turns them into the
headless ``trigger_capture`` over the sample store; the dock arms and disarms it and acts on
the capture it finds (pauses on its window).
"""

from __future__ import annotations

from PySide6.QtGui import QAction
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QDoubleSpinBox,
    QHBoxLayout,
    QLabel,
    QToolBar,
    QWidget,
)

from workbench.acquire.buffers import SampleStore
from workbench.plots.readout import Capture, trigger_capture


class PlotToolBar(QToolBar):
    def __init__(self, owner: QWidget, history_s: float) -> None:
        super().__init__()
        self.pause_action = QAction("Pause", owner, checkable=True)
        self.auto_action = QAction("Autoscale", owner)
        self.tabbed_action = QAction("Tabbed", owner, checkable=True)
        self.cursor_action = QAction("A/B cursors", owner, checkable=True)
        self.xy_action = QAction("New XY plot", owner)
        self.csv_action = QAction("CSV…", owner)
        self.image_action = QAction("PNG/SVG…", owner)
        self.clear_action = QAction("Clear plots", owner)
        for action in (self.pause_action, self.auto_action, self.tabbed_action,
                       self.cursor_action, self.xy_action, self.csv_action, self.image_action,
                       self.clear_action):
            self.addAction(action)
        self.history = QDoubleSpinBox(minimum=1, maximum=3600, value=history_s,
                                      suffix=" s history", decimals=0)
        self.addWidget(self.history)


class TriggerBar(QHBoxLayout):
    def __init__(self) -> None:
        super().__init__()
        self.channel = QComboBox()
        self.channel.setMinimumContentsLength(24)  # long C paths stay readable
        self.channel.setSizeAdjustPolicy(
            QComboBox.SizeAdjustPolicy.AdjustToMinimumContentsLengthWithIcon)
        self.level = QDoubleSpinBox(minimum=-1e9, maximum=1e9, decimals=3)
        self.edge = QComboBox()
        self.edge.addItems(["rising", "falling", "either"])
        self.pre = QDoubleSpinBox(minimum=0, maximum=1, value=0.25, singleStep=0.05)
        self.arm_box = QCheckBox("Arm trigger")
        for label, widget in (("Trigger", self.channel), ("level", self.level),
                              ("", self.edge), ("pre", self.pre)):
            if label:
                self.addWidget(QLabel(label))
            self.addWidget(widget)
        self.addWidget(self.arm_box)
        self.addStretch(1)

    def set_channels(self, paths: list[str]) -> None:
        """Offer ``paths``, keeping the chosen one if it is still among them."""
        current = self.channel.currentText()
        self.channel.clear()
        self.channel.addItems(paths)
        if current in paths:
            self.channel.setCurrentText(current)

    def capture(self, store: SampleStore, armed_at: float, t_end: float,
                span_s: float) -> Capture | None:
        return trigger_capture(store, self.channel.currentText(), armed_at, t_end,
                               span_s=span_s, level=self.level.value(),
                               edge=self.edge.currentText(), pre=self.pre.value())
