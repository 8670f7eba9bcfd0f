"""The connection dialog: simulated robot, a serial port with baud rate, or any URL; ELF and map.

Serial ports are listed with pyserial's ``serial.tools.list_ports``; ELF and map fields offer
the recently used files (kept by ``RecentFiles`` in the Qt settings) and a file picker. The
dialog only produces ``LinkSettings``; opening the link is the worker's job, and a missing
file or unreachable port is reported by the window after the attempt.
"""

from __future__ import annotations

from PySide6.QtCore import QSettings
from PySide6.QtWidgets import (
    QButtonGroup,
    QComboBox,
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QPushButton,
    QRadioButton,
    QWidget,
)
from serial.tools import list_ports

from workbench.model.link_worker import LinkSettings
from workbench.model.records import DEFAULT_BAUDRATE

BAUD_RATES = (9600, 57600, 115200, 230400, 460800, 500000, 921600, 1000000, 2000000)
RECENT_MAX = 8


class RecentFiles:
    """Most-recently-used lists in the Qt settings, one per kind (elf, map, url)."""

    def __init__(self, settings: QSettings | None = None) -> None:
        self.settings = settings or QSettings("firmware-workbench", "workbench")

    def get(self, kind: str) -> list[str]:
        value = self.settings.value(f"recent/{kind}", [])
        if isinstance(value, str):
            value = [value]
        return [v for v in value if isinstance(v, str) and v]

    def add(self, kind: str, item: str | None) -> None:
        if not item:
            return
        items = [item, *[v for v in self.get(kind) if v != item]][:RECENT_MAX]
        self.settings.setValue(f"recent/{kind}", items)


def _editable_combo(items: list[str], current: str = "") -> QComboBox:
    box = QComboBox()
    box.setEditable(True)
    box.addItems(items)
    box.setEditText(current)
    box.setMinimumWidth(320)
    return box


class ConnectDialog(QDialog):
    def __init__(self, recent: RecentFiles, current: LinkSettings | None = None,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Connect to a target")
        self.recent = recent
        self.sim_button = QRadioButton("Simulated robot (in process)")
        self.serial_button = QRadioButton("Serial port")
        self.url_button = QRadioButton("URL")
        group = QButtonGroup(self)
        for button in (self.sim_button, self.serial_button, self.url_button):
            group.addButton(button)
        self.port_box = QComboBox()
        self.port_box.setEditable(True)
        rescan = QPushButton("Rescan")
        rescan.clicked.connect(self.scan_ports)
        self.baud_box = QComboBox()
        self.baud_box.setEditable(True)
        self.baud_box.addItems([str(b) for b in BAUD_RATES])
        self.baud_box.setCurrentText(str(DEFAULT_BAUDRATE))
        self.url_box = _editable_combo(recent.get("url"), "socket://127.0.0.1:5555")
        self.elf_box = _editable_combo(recent.get("elf"))
        self.map_box = _editable_combo(recent.get("map"))
        elf_pick = QPushButton("…")
        map_pick = QPushButton("…")
        elf_pick.clicked.connect(lambda: self._pick(self.elf_box, "ELF files (*.elf *.so *)"))
        map_pick.clicked.connect(lambda: self._pick(self.map_box, "Map files (*.map)"))
        self.hint = QLabel("For the simulated robot the ELF and map may stay empty: the "
                           "bundled build is used.")
        self.hint.setWordWrap(True)

        grid = QGridLayout()
        grid.addWidget(self.sim_button, 0, 0, 1, 3)
        grid.addWidget(self.serial_button, 1, 0)
        ports = QHBoxLayout()
        ports.addWidget(self.port_box, 1)
        ports.addWidget(rescan)
        ports.addWidget(QLabel("baud"))
        ports.addWidget(self.baud_box)
        grid.addLayout(ports, 1, 1, 1, 2)
        grid.addWidget(self.url_button, 2, 0)
        grid.addWidget(self.url_box, 2, 1, 1, 2)
        grid.addWidget(QLabel("ELF"), 3, 0)
        grid.addWidget(self.elf_box, 3, 1)
        grid.addWidget(elf_pick, 3, 2)
        grid.addWidget(QLabel("Map"), 4, 0)
        grid.addWidget(self.map_box, 4, 1)
        grid.addWidget(map_pick, 4, 2)
        grid.addWidget(self.hint, 5, 0, 1, 3)
        buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                                   | QDialogButtonBox.StandardButton.Cancel)
        buttons.accepted.connect(self.accept)
        buttons.rejected.connect(self.reject)
        grid.addWidget(buttons, 6, 0, 1, 3)
        self.setLayout(grid)

        self.scan_ports()
        self._show(current)

    def scan_ports(self) -> None:
        current = self.port_box.currentText()
        self.port_box.clear()
        for port in sorted(list_ports.comports(), key=lambda p: p.device):
            label = f"{port.device}" + (f" — {port.description}" if port.description
                                        and port.description != "n/a" else "")
            self.port_box.addItem(label, port.device)
        if current:
            self.port_box.setEditText(current)

    def _show(self, current: LinkSettings | None) -> None:
        if current is None or current.url.startswith("sim://"):
            self.sim_button.setChecked(True)
        elif "://" in current.url:
            self.url_button.setChecked(True)
            self.url_box.setEditText(current.url)
        else:
            self.serial_button.setChecked(True)
            self.port_box.setEditText(current.url)
            self.baud_box.setCurrentText(str(current.baudrate))
        if current is not None:
            self.elf_box.setEditText(current.elf or "")
            self.map_box.setEditText(current.map_path or "")

    def _pick(self, box: QComboBox, pattern: str) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Choose a file", box.currentText(), pattern)
        if path:
            box.setEditText(path)

    def settings(self) -> LinkSettings:
        """The chosen target; ``ValueError`` for a baud rate that is not a positive number."""
        if self.sim_button.isChecked():
            url = "sim://"
        elif self.serial_button.isChecked():
            text = self.port_box.currentText().strip()
            listed = self.port_box.currentIndex() >= 0 and text == self.port_box.itemText(
                self.port_box.currentIndex())
            # A listed port is named by its device; anything typed is taken as it is.
            url = self.port_box.currentData() if listed else text.split(" — ")[0]
        else:
            url = self.url_box.currentText().strip()
        baud_text = self.baud_box.currentText().strip()
        if not baud_text.isdigit() or int(baud_text) <= 0:
            raise ValueError(f"baud rate {baud_text!r} is not a positive number")
        elf = self.elf_box.currentText().strip() or None
        map_path = self.map_box.currentText().strip() or None
        return LinkSettings(url, elf, map_path, int(baud_text))
