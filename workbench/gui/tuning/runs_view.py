"""The tuning dock's runs: the overlay of every run on one channel, and the runs table.

``RunsView`` is a splitter of the overlay (a channel box, a status line and the plot of each
run's channel against the time since its event) over the table of the runs' metrics on that
channel; the text comes from ``workbench.tuning.runs``. The overlay gets most of the room and
the splitter takes what the dock leaves below the gain rows, whatever the plot's own wish.
"""

from __future__ import annotations

import pyqtgraph as pg
from PySide6.QtCore import Qt
from PySide6.QtWidgets import (
    QComboBox,
    QHBoxLayout,
    QLabel,
    QSizePolicy,
    QSplitter,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from workbench.tuning import runs as text
from workbench.tuning.experiments import TILT, Run


class RunsView(QSplitter):
    def __init__(self) -> None:
        super().__init__(Qt.Orientation.Vertical)
        self.plot = pg.PlotWidget()
        self.plot.setLabel("left", TILT)
        self.plot.setLabel("bottom", "time after the event", "s")
        self.plot.addLegend()
        self.channel = QComboBox()
        self.channel.setToolTip("the channel overlaid and measured in the table")
        self.status = QLabel("")
        plot_row = QHBoxLayout()
        plot_row.addWidget(QLabel("Channel"))
        plot_row.addWidget(self.channel, 1)
        plot_row.addWidget(self.status, 1)
        plot_box = QWidget()
        plot_layout = QVBoxLayout(plot_box)
        plot_layout.setContentsMargins(0, 0, 0, 0)
        plot_layout.addLayout(plot_row)
        plot_layout.addWidget(self.plot, 1)
        self.table = QTableWidget(0, len(text.RUN_COLUMNS))
        self.table.setHorizontalHeaderLabels(list(text.RUN_COLUMNS))
        self.addWidget(plot_box)
        self.addWidget(self.table)
        self.setStretchFactor(0, 2)  # the overlay gets most of the room below the rows
        self.setSizes([2, 1])  # from the start, not only of what a resize adds
        # What is left below the rows, whatever the overlay's own wish (a plot asks for 480 px).
        self.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Ignored)
        self.setMinimumHeight(self.minimumSizeHint().height())

    def offer_channels(self, run: Run) -> None:
        """Add the new run's channels to the box; keep the chosen one if the run has it,
        else choose the run's own (tilt, or what it stepped). Reports no change: the caller
        redraws once."""
        known = {self.channel.itemText(i) for i in range(self.channel.count())}
        keep = self.channel.currentText() if known else ""
        self.channel.blockSignals(True)
        try:
            self.channel.addItems(text.new_channels(known, run))
            self.channel.setCurrentText(keep if keep in run.channels
                                        else text.primary_channel(run))
        finally:
            self.channel.blockSignals(False)

    def show_runs(self, runs: list[Run]) -> None:
        """Overlay and tabulate ``runs`` on the chosen channel."""
        channel = self.channel.currentText()
        self.plot.clear()
        self.plot.setLabel("left", channel)
        for k, run in enumerate(runs):
            if channel in run.channels:
                self.plot.plot(run.t - run.event_s, run.channels[channel],
                               pen=pg.intColor(k, hues=9), name=text.legend_name(k, run))
        self.table.setRowCount(0)
        for k, run in enumerate(runs):
            self.table.insertRow(k)
            for col, cell in enumerate(text.table_row(k, run, channel)):
                self.table.setItem(k, col, QTableWidgetItem(cell))
