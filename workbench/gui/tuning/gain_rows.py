"""The tuning dock's gain rows: a spin box and a slider per gain, in a grid of controllers.

``GainRow`` keeps the spin box and slider of one gain in step without echoing edits back;
``GainGrid`` lays out one row per controller (Kp, Ki, Kd, output limit, each bounded by its
registered range) and a link box per partner pair (left/right, pitch/roll), and reports edits
and link toggles to the dock; ``RowsScroll`` shows the rows in full where there is room and
scrolls where there is not.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QSize, Qt
from PySide6.QtWidgets import (
    QCheckBox,
    QDoubleSpinBox,
    QGridLayout,
    QLabel,
    QScrollArea,
    QSizePolicy,
    QSlider,
    QWidget,
)

from workbench.tuning import controllers as ctl

SLIDER_STEPS = 1000
HEADINGS = ("controller", "Kp", "", "Ki", "", "Kd", "", "limit", "")


class GainRow:
    """Spin box and slider of one gain, kept in step without echoing edits back."""

    def __init__(self, gain: ctl.Gain, on_edit: Any) -> None:
        self.gain = gain
        self.spin = QDoubleSpinBox()
        self.spin.setDecimals(4)
        self.spin.setRange(gain.minimum, gain.maximum)
        self.spin.setSingleStep((gain.maximum - gain.minimum) / 200.0)
        self.spin.setKeyboardTracking(False)
        self.slider = QSlider(Qt.Orientation.Horizontal)
        self.slider.setRange(0, SLIDER_STEPS)
        self._on_edit = on_edit
        self._quiet = False
        self.spin.valueChanged.connect(lambda v: self._edited(float(v)))
        self.slider.valueChanged.connect(lambda s: self._edited(self._from_slider(s)))

    def _from_slider(self, s: int) -> float:
        g = self.gain
        return g.minimum + (g.maximum - g.minimum) * s / SLIDER_STEPS

    def show(self, value: float) -> None:
        self._quiet = True
        try:
            self.spin.setValue(value)
            g = self.gain
            span = g.maximum - g.minimum
            self.slider.setValue(round((value - g.minimum) / span * SLIDER_STEPS) if span else 0)
        finally:
            self._quiet = False

    def _edited(self, value: float) -> None:
        if not self._quiet:
            self._on_edit(self.gain.name, value)


class RowsScroll(QScrollArea):
    """A scroll area that asks for its rows' full height (and grows no taller), so a layout
    shows them all where there is room; its minimum stays a scroll area's."""

    def __init__(self, rows: QWidget) -> None:
        super().__init__()
        self.setWidgetResizable(True)
        self.setWidget(rows)
        self.setSizePolicy(QSizePolicy.Policy.Preferred, QSizePolicy.Policy.Maximum)

    def sizeHint(self) -> QSize:
        rows = self.widget().sizeHint()
        frame = 2 * self.frameWidth()
        return QSize(rows.width() + frame + self.verticalScrollBar().sizeHint().width(),
                     rows.height() + frame)


class GainGrid(QGridLayout):
    """The rows of the discovered controllers; ``rows`` and ``link_boxes`` by gain name."""

    def __init__(self, area: QWidget, on_edit: Callable[[str, float], None],
                 on_link: Callable[[str, str, bool], None]) -> None:
        super().__init__(area)
        self._on_edit = on_edit
        self._on_link = on_link
        self.rows: dict[str, GainRow] = {}
        self.link_boxes: dict[tuple[str, str], QCheckBox] = {}

    def show_controllers(self, found: list[ctl.Controller], values: dict[str, float]) -> None:
        """Rebuild for ``found``, each row showing ``values`` (by gain name)."""
        while self.count():
            item = self.takeAt(0)
            if item.widget() is not None:
                item.widget().deleteLater()
        self.rows = {}
        self.link_boxes = {}
        if not found:
            self.addWidget(QLabel("no controllers (no parameter named *.kp)"), 0, 0)
            return
        for col, head in enumerate(HEADINGS):
            self.addWidget(QLabel(f"<b>{head}</b>"), 0, col)
        for r, c in enumerate(found, start=1):
            self.addWidget(QLabel(c.name), r, 0)
            for k, term in enumerate(("kp", "ki", "kd")):
                if term in c.gains:
                    self._add_row(c.gains[term], values, r, 1 + 2 * k)
            if c.output_limit is not None and c.output_limit.name not in self.rows:
                self._add_row(c.output_limit, values, r, 7)
        row = len(found) + 1
        for col, (a, b) in enumerate(ctl.partners(found)):
            box = QCheckBox(f"link {a.rsplit('.', 1)[-1]} ↔ {b.rsplit('.', 1)[-1]}")
            box.toggled.connect(lambda on, a=a, b=b: self._on_link(a, b, on))
            self.addWidget(box, row + col // 3, col % 3 * 3, 1, 3)
            self.link_boxes[(a, b)] = box

    def _add_row(self, gain: ctl.Gain, values: dict[str, float], r: int, col: int) -> None:
        row = GainRow(gain, self._on_edit)
        row.show(values[gain.name])
        self.addWidget(row.spin, r, col)
        self.addWidget(row.slider, r, col + 1)
        self.rows[gain.name] = row

    def show_values(self, values: dict[str, float]) -> None:
        """Show ``values`` in the rows they belong to (others are ignored)."""
        for name, value in values.items():
            if name in self.rows:
                self.rows[name].show(value)
