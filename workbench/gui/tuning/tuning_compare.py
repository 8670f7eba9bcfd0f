"""The gain-set compare view: saved sets and the target's current gains side by side.

A thin view over ``gainsets.compare_sets``: tick two or more saved sets (and, if wanted, the
values the target holds now) and the table shows one column per set and one row per
parameter. Rows where the columns disagree are tinted and their cells that differ from the
first column are bold; *only differences* hides the rows that agree.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from PySide6.QtCore import Qt
from PySide6.QtGui import QBrush, QColor, QFont
from PySide6.QtWidgets import (
    QCheckBox,
    QDialog,
    QDialogButtonBox,
    QHBoxLayout,
    QLabel,
    QListWidget,
    QListWidgetItem,
    QTableWidget,
    QTableWidgetItem,
    QVBoxLayout,
    QWidget,
)

from workbench.tuning.gainsets import Comparison, GainSet, GainSetError, GainSetStore, compare_sets

DIFF_BRUSH = QBrush(QColor(255, 236, 179))  # amber: visible on light and dark themes


class CompareDialog(QDialog):
    def __init__(self, store: GainSetStore, current: Callable[[], Mapping[str, float] | None],
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Compare gain sets")
        self.store = store
        self._current = current
        self.comparison: Comparison | None = None
        self.sets = QListWidget()
        for name in store.names():
            item = QListWidgetItem(name)
            item.setFlags(item.flags() | Qt.ItemFlag.ItemIsUserCheckable)
            item.setCheckState(Qt.CheckState.Unchecked)
            self.sets.addItem(item)
        self.sets.itemChanged.connect(lambda _item: self.update_table())
        self.with_current = QCheckBox("target now")
        self.with_current.setChecked(True)
        self.with_current.toggled.connect(lambda _on: self.update_table())
        self.only_differences = QCheckBox("only differences")
        self.only_differences.toggled.connect(lambda _on: self.update_table())
        self.summary = QLabel("")
        self.table = QTableWidget(0, 0)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Close)
        buttons.rejected.connect(self.reject)
        left = QVBoxLayout()
        left.addWidget(QLabel("Saved sets"))
        left.addWidget(self.sets)
        left.addWidget(self.with_current)
        left.addWidget(self.only_differences)
        right = QVBoxLayout()
        right.addWidget(self.table)
        right.addWidget(self.summary)
        body = QHBoxLayout()
        body.addLayout(left, 1)
        body.addLayout(right, 3)
        layout = QVBoxLayout(self)
        layout.addLayout(body)
        layout.addWidget(buttons)
        self.resize(820, 420)

    def check(self, names: list[str]) -> None:
        """Tick exactly ``names`` among the saved sets."""
        for i in range(self.sets.count()):
            item = self.sets.item(i)
            item.setCheckState(Qt.CheckState.Checked if item.text() in names
                               else Qt.CheckState.Unchecked)
        self.update_table()

    def chosen(self) -> list[str]:
        return [self.sets.item(i).text() for i in range(self.sets.count())
                if self.sets.item(i).checkState() == Qt.CheckState.Checked]

    def update_table(self) -> None:
        sets: list[GainSet] = []
        for name in self.chosen():
            try:
                sets.append(self.store.load(name))
            except GainSetError as exc:
                self.summary.setText(str(exc))
                return
        current = self._current() if self.with_current.isChecked() else None
        if len(sets) + (current is not None) < 2:
            self.comparison = None
            self.table.setRowCount(0)
            self.table.setColumnCount(0)
            self.summary.setText("tick two sets, or one and the target")
            return
        comparison = compare_sets(sets, current)
        self.comparison = comparison
        rows = comparison.differing if self.only_differences.isChecked() else comparison.rows
        self.table.setColumnCount(len(comparison.columns))
        self.table.setHorizontalHeaderLabels(list(comparison.columns))
        self.table.setRowCount(len(rows))
        self.table.setVerticalHeaderLabels([r.name for r in rows])
        bold = QFont()
        bold.setBold(True)
        for r, row in enumerate(rows):
            for c, value in enumerate(row.values):
                item = QTableWidgetItem("–" if value is None else f"{value:.6g}")
                item.setFlags(item.flags() & ~Qt.ItemFlag.ItemIsEditable)
                if row.differs:
                    item.setBackground(DIFF_BRUSH)
                    if c > 0 and row.differs_at(c):
                        item.setFont(bold)
                self.table.setItem(r, c, item)
        self.table.resizeColumnsToContents()
        self.summary.setText(f"{len(comparison.differing)} of {len(comparison.rows)} "
                             "parameters differ")

    def highlighted(self) -> list[str]:
        """Names of the rows shown tinted (for tests and scripts)."""
        out = []
        for r in range(self.table.rowCount()):
            item = self.table.item(r, 0)
            if item is not None and item.background() == DIFF_BRUSH:
                out.append(self.table.verticalHeaderItem(r).text())
        return out
