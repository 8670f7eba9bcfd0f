"""Where the Record button's files go and what they are called, chosen by the user and kept.

``RecordPlace`` holds the folder and the file-name pattern in the Qt settings (so the next
session records to the same place); until the user picks a folder it is the default:
``$WORKBENCH_RECORDINGS`` or ``~/workbench-recordings``. The pattern names a file from the
moment and the firmware: ``{date}`` (YYYYMMDD), ``{time}`` (HHMMSS) and ``{firmware}`` (the
connected firmware's name, ``target`` without one), ``.mcap`` added when it is not there, any
character a file name should not carry turned into ``_``, and ``-2``, ``-3``… added rather
than overwrite a file. ``RecordSettingsDialog`` edits both, the default folder shown beside
the chosen one, and previews the next file's name.
"""

from __future__ import annotations

import os
import re
import string
import time
from pathlib import Path

from PySide6.QtCore import QSettings
from PySide6.QtWidgets import (
    QDialog,
    QDialogButtonBox,
    QFileDialog,
    QGridLayout,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPushButton,
    QWidget,
)

RECORDINGS_ENV = "WORKBENCH_RECORDINGS"  # the default folder, when set
DEFAULT_PATTERN = "{firmware}-{date}-{time}"
FIELDS = ("date", "time", "firmware")
NO_FIRMWARE = "target"
DIRECTORY_KEY = "recording/directory"
PATTERN_KEY = "recording/pattern"


def default_directory() -> Path:
    return Path(os.environ.get(RECORDINGS_ENV) or Path.home() / "workbench-recordings")


def check_pattern(pattern: str) -> None:
    """``ValueError`` (saying why) unless ``pattern`` is a file-name pattern of ``FIELDS``."""
    if not pattern.strip():
        raise ValueError("the file name pattern is empty")
    try:
        parsed = list(string.Formatter().parse(pattern))
    except ValueError as exc:
        raise ValueError(f"the file name pattern {pattern!r}: {exc}") from None
    for _text, name, spec, conversion in parsed:
        if name is not None and (name not in FIELDS or spec or conversion):
            raise ValueError(f"the file name pattern {pattern!r} has {{{name}}}: it may "
                             f"use {', '.join('{' + f + '}' for f in FIELDS)}")
    if "/" in pattern or "\\" in pattern:
        raise ValueError("the file name pattern names a file, not a folder")


def file_name(pattern: str, firmware: str | None, when: float | None = None) -> str:
    """The file name ``pattern`` gives at ``when`` (Unix s, default now) for ``firmware``."""
    check_pattern(pattern)
    moment = time.localtime(when)
    name = pattern.format(date=time.strftime("%Y%m%d", moment),
                          time=time.strftime("%H%M%S", moment),
                          firmware=firmware or NO_FIRMWARE)
    name = re.sub(r"[^A-Za-z0-9._+-]+", "_", name).strip("._") or "recording"
    return name if name.lower().endswith(".mcap") else name + ".mcap"


def free_path(directory: Path, name: str) -> Path:
    """``directory / name``, or with ``-2``, ``-3``… before the suffix if that is taken."""
    path = directory / name
    stem, suffix = path.stem, path.suffix
    n = 1
    while path.exists():
        n += 1
        path = directory / f"{stem}-{n}{suffix}"
    return path


class RecordPlace:
    """The folder and the name pattern, kept in ``settings``; see the module docstring."""

    def __init__(self, settings: QSettings | None = None) -> None:
        self.settings = settings or QSettings("firmware-workbench", "workbench")

    @property
    def directory(self) -> Path:
        chosen = self.settings.value(DIRECTORY_KEY, "")
        return Path(chosen) if isinstance(chosen, str) and chosen else default_directory()

    @property
    def chosen(self) -> bool:
        """Whether the user chose the folder (else it is the default)."""
        value = self.settings.value(DIRECTORY_KEY, "")
        return isinstance(value, str) and bool(value)

    @property
    def pattern(self) -> str:
        value = self.settings.value(PATTERN_KEY, "")
        if isinstance(value, str) and value:
            try:
                check_pattern(value)
            except ValueError:
                return DEFAULT_PATTERN  # a pattern gone bad in the file: not a failure here
            return value
        return DEFAULT_PATTERN

    def set(self, directory: str | Path | None, pattern: str) -> None:
        """Keep ``directory`` (None or empty: back to the default) and ``pattern``
        (``ValueError`` if it is not one, and then nothing is kept)."""
        check_pattern(pattern)
        self.settings.setValue(DIRECTORY_KEY, str(directory) if directory else "")
        self.settings.setValue(PATTERN_KEY, pattern)
        self.settings.sync()

    def next_path(self, firmware: str | None, when: float | None = None) -> Path:
        directory = self.directory
        return free_path(directory, file_name(self.pattern, firmware, when))


class RecordSettingsDialog(QDialog):
    """The folder (the default shown, one click back to it) and the name pattern."""

    def __init__(self, place: RecordPlace, firmware: str | None,
                 parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.setWindowTitle("Recording folder and file name")
        self.place = place
        self.firmware = firmware
        self.folder = QLineEdit(str(place.directory) if place.chosen else "")
        self.folder.setPlaceholderText(str(default_directory()))
        self.folder.setMinimumWidth(360)
        browse = QPushButton("Browse…")
        browse.clicked.connect(self._browse)
        default = QPushButton("Default")
        default.setToolTip(f"record to {default_directory()}")
        default.clicked.connect(self.folder.clear)
        self.default_label = QLabel(f"default: {default_directory()}")
        self.pattern = QLineEdit(place.pattern)
        self.pattern.setToolTip("{date} YYYYMMDD, {time} HHMMSS, {firmware} the firmware's "
                                "name")
        self.preview = QLabel()
        self.buttons = QDialogButtonBox(QDialogButtonBox.StandardButton.Ok
                                        | QDialogButtonBox.StandardButton.Cancel)
        self.buttons.accepted.connect(self.accept)
        self.buttons.rejected.connect(self.reject)
        row = QHBoxLayout()
        row.addWidget(self.folder, 1)
        row.addWidget(browse)
        row.addWidget(default)
        grid = QGridLayout(self)
        grid.addWidget(QLabel("Folder"), 0, 0)
        grid.addLayout(row, 0, 1)
        grid.addWidget(self.default_label, 1, 1)
        grid.addWidget(QLabel("File name"), 2, 0)
        grid.addWidget(self.pattern, 2, 1)
        grid.addWidget(self.preview, 3, 1)
        grid.addWidget(self.buttons, 4, 0, 1, 2)
        self.folder.textChanged.connect(self._update_preview)
        self.pattern.textChanged.connect(self._update_preview)
        self._update_preview()

    def directory(self) -> Path:
        text = self.folder.text().strip()
        return Path(text).expanduser() if text else default_directory()

    def _update_preview(self) -> None:
        ok = self.buttons.button(QDialogButtonBox.StandardButton.Ok)
        try:
            name = file_name(self.pattern.text(), self.firmware)
        except ValueError as exc:
            self.preview.setText(str(exc))
            ok.setEnabled(False)
            return
        ok.setEnabled(True)
        self.preview.setText(f"next: {self.directory() / name}")

    def _browse(self) -> None:
        chosen = QFileDialog.getExistingDirectory(self, "Record to", str(self.directory()))
        if chosen:
            self.folder.setText(chosen)

    def accept(self) -> None:
        text = self.folder.text().strip()
        try:
            self.place.set(Path(text).expanduser() if text else None, self.pattern.text())
        except ValueError as exc:
            self.preview.setText(str(exc))
            return
        super().accept()
