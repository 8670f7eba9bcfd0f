"""The command bar: one button per firmware command the connected target supports.

Buttons come from ``workbench.model.commands.COMMANDS`` filtered by the HELLO capabilities,
grouped in boxes; each runs on the link worker and reports in the status bar. The status-rate
box sets how often the firmware sends its STATUS record.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import Signal
from PySide6.QtWidgets import (
    QGroupBox,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QSpinBox,
    QVBoxLayout,
    QWidget,
)

from firmware_bridge.protocol import Capability
from workbench.model.commands import CommandSpec, available


class CommandPanel(QWidget):
    message = Signal(str)

    def __init__(self, bridge: Any, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.bridge = bridge
        self.buttons: dict[str, QPushButton] = {}
        self._layout = QHBoxLayout(self)
        self._layout.setContentsMargins(2, 2, 2, 2)
        self.placeholder = QLabel("Connect to a target to see its commands.")
        self._layout.addWidget(self.placeholder)
        self._boxes: list[QWidget] = []
        self.period_box = QSpinBox()
        self.period_box.setRange(0, 60000)
        self.period_box.setSingleStep(100)
        self.period_box.setValue(500)
        self.period_box.setSuffix(" ms")
        self.period_box.setToolTip("STATUS period (0 stops it)")
        self.period_box.editingFinished.connect(self._set_period)

    def set_capabilities(self, capabilities: Capability | int | None) -> None:
        for box in self._boxes:
            self._layout.removeWidget(box)
            box.deleteLater()
        self._boxes.clear()
        self.buttons.clear()
        self.placeholder.setVisible(capabilities is None)
        if capabilities is None:
            return
        groups: dict[str, QVBoxLayout] = {}
        for spec in available(capabilities):
            if spec.group not in groups:
                box = QGroupBox(spec.group)
                groups[spec.group] = QVBoxLayout(box)
                groups[spec.group].setContentsMargins(4, 2, 4, 2)
                self._layout.addWidget(box)
                self._boxes.append(box)
            button = QPushButton(spec.label)
            button.setToolTip(spec.tooltip)
            button.clicked.connect(lambda _=False, s=spec: self.run(s))
            groups[spec.group].addWidget(button)
            self.buttons[spec.label] = button
        if Capability(capabilities) & Capability.STATUS and "Firmware" in groups:
            row = QHBoxLayout()
            row.addWidget(QLabel("Status every"))
            row.addWidget(self.period_box)
            groups["Firmware"].addLayout(row)
        if not Capability(capabilities) & Capability.MOTION:
            note = QLabel("This firmware offers no motion\nor robot commands yet.")
            note.setStyleSheet("color: #666")
            self._layout.addWidget(note)
            self._boxes.append(note)
        self._layout.addStretch(1)

    def run(self, spec: CommandSpec) -> None:
        def finished(result: Any, error: BaseException | None) -> None:
            if error is not None:
                self.message.emit(f"{spec.label}: {error}")
            else:
                self.message.emit(f"{spec.done}: {result}" if isinstance(result, str)
                                  else spec.done)

        self.bridge.run(lambda info, target: spec.action(target), finished)

    def _set_period(self) -> None:
        period = self.period_box.value()

        def finished(result: Any, error: BaseException | None) -> None:
            if error is not None:
                self.message.emit(f"status period not set: {error}")
            else:
                self.period_box.setValue(int(result))
                self.message.emit(f"status every {result} ms")

        self.bridge.run(lambda info, target: target.set_status_period(period), finished)
