"""The dialog behind a double-click on a legend row: one curve's colour, visibility, scale, offset.

It edits a copy of the curve's settings and hands them back only when accepted, so Cancel or a
bad entry changes nothing. The colour is typed as ``#rrggbb`` or picked with Qt's colour
dialog; while the text is not a colour the OK button is disabled and the dialog says why.
"Remove curve" closes the dialog asking the caller to drop the curve. The dialog is opened
non-modally with ``open()`` (the plots keep running behind it) and reports through signals.
"""

from __future__ import annotations

from dataclasses import replace

from PySide6.QtCore import Signal
from PySide6.QtGui import QColor
from PySide6.QtWidgets import (
    QCheckBox,
    QColorDialog,
    QDialog,
    QDialogButtonBox,
    QDoubleSpinBox,
    QFormLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QWidget,
)

from workbench.plots.plot_model import CurveState, is_colour

LIMIT = 1e9  # the spin boxes' range: wide enough for any unit conversion


class CurveDialog(QDialog):
    """Edit one curve; ``accepted_curve`` carries the new settings, ``remove_requested`` none."""

    accepted_curve = Signal(object)  # CurveState
    remove_requested = Signal()

    def __init__(self, curve: CurveState, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle(f"Curve {curve.path}")
        self.curve = curve
        form = QFormLayout(self)
        form.addRow(QLabel(curve.path))
        self.color_edit = QLineEdit(curve.color)
        self.color_edit.setMaxLength(7)
        pick = QPushButton("Pick…")
        pick.clicked.connect(self._pick_colour)
        row = QHBoxLayout()
        row.addWidget(self.color_edit, 1)
        row.addWidget(pick)
        form.addRow("Colour", row)
        self.visible_box = QCheckBox("shown")
        self.visible_box.setChecked(curve.visible)
        form.addRow("Visible", self.visible_box)
        self.scale_spin = QDoubleSpinBox(minimum=-LIMIT, maximum=LIMIT, decimals=6,
                                         value=curve.scale)
        self.offset_spin = QDoubleSpinBox(minimum=-LIMIT, maximum=LIMIT, decimals=6,
                                          value=curve.offset)
        form.addRow("Scale", self.scale_spin)
        form.addRow("Offset", self.offset_spin)
        self.error = QLabel("")
        self.error.setStyleSheet("color: #b00;")
        form.addRow(self.error)
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                                        | QDialogButtonBox.StandardButton.Cancel)
        self.remove_button = self.buttons.addButton(
            "Remove curve", QDialogButtonBox.ButtonRole.DestructiveRole)
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        self.remove_button.clicked.connect(self._remove)
        form.addRow(self.buttons)
        self.color_edit.textChanged.connect(self._check)
        self._check()

    def _pick_colour(self) -> None:
        color = QColorDialog.getColor(QColor(self.color_edit.text()), self, "Curve colour")
        if color.isValid():
            self.color_edit.setText(color.name())

    def _check(self) -> None:
        ok = is_colour(self.color_edit.text())
        self.error.setText("" if ok else "colour must be #rgb or #rrggbb")
        self.buttons.button(QDialogButtonBox.StandardButton.Ok).setEnabled(ok)

    def edited(self) -> CurveState:
        """The settings as entered (the curve given to the dialog is left untouched)."""
        return replace(self.curve, color=self.color_edit.text(),
                       visible=self.visible_box.isChecked(), scale=self.scale_spin.value(),
                       offset=self.offset_spin.value())

    def accept(self) -> None:
        if not is_colour(self.color_edit.text()):
            return  # the button is disabled; Enter in the field must not get past it either
        self.accepted_curve.emit(self.edited())
        super().accept()

    def _remove(self) -> None:
        self.remove_requested.emit()
        super().reject()
