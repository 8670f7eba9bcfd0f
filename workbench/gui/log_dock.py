"""The protocol log dock: firmware messages, decoded frames and workbench events.

The view pulls new entries from the shared ``LogBuffer`` on a timer (a flood of frames costs
one append per tick), shows those the ``LogFilter`` accepts and keeps at most ``MAX_LINES``
lines. The level selector filters what is shown and also sets the firmware's own log level,
so debug messages are only sent when someone looks at them.
"""

from __future__ import annotations

from PySide6.QtCore import QTimer, Signal
from PySide6.QtGui import QFont, QFontDatabase
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QFileDialog,
    QHBoxLayout,
    QLabel,
    QLineEdit,
    QPlainTextEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from workbench.model.log_buffer import LogBuffer, LogFilter, save_entries
from workbench.model.records import LogLevel

MAX_LINES = 5000
PULL_INTERVAL_MS = 100
LEVELS = (LogLevel.DEBUG, LogLevel.INFO, LogLevel.WARNING, LogLevel.ERROR)


class LogPanel(QWidget):
    levelChosen = Signal(object)  # LogLevel: the window sets the firmware's level
    message = Signal(str)

    def __init__(self, buffer: LogBuffer, parent: QWidget | None = None) -> None:
        super().__init__(parent)
        self.buffer = buffer
        self.filter = LogFilter()
        self._next_serial = 0
        self.paused = False

        self.level_box = QComboBox()
        for level in LEVELS:
            self.level_box.addItem(level.name.lower(), level)
        self.level_box.setCurrentIndex(LEVELS.index(self.filter.level))
        self.level_box.setToolTip("show messages of this priority and above; also sets the "
                                  "firmware's log level")
        self.frames_box = QCheckBox("frames")
        self.frames_box.setChecked(self.filter.show_frames)
        self.frames_box.setToolTip("show the decoded frames exchanged with the target")
        self.text_box = QLineEdit()
        self.text_box.setPlaceholderText("filter text")
        self.text_box.setClearButtonEnabled(True)
        self.pause_button = QPushButton("Pause")
        self.pause_button.setCheckable(True)
        clear_button = QPushButton("Clear")
        save_button = QPushButton("Save…")

        self.view = QPlainTextEdit()
        self.view.setReadOnly(True)
        self.view.setMaximumBlockCount(MAX_LINES)
        self.view.setLineWrapMode(QPlainTextEdit.LineWrapMode.NoWrap)
        font = QFontDatabase.systemFont(QFontDatabase.SystemFont.FixedFont)
        font.setStyleHint(QFont.StyleHint.Monospace)
        self.view.setFont(font)

        bar = QHBoxLayout()
        bar.addWidget(QLabel("Level"))
        bar.addWidget(self.level_box)
        bar.addWidget(self.frames_box)
        bar.addWidget(self.text_box, 1)
        bar.addWidget(self.pause_button)
        bar.addWidget(clear_button)
        bar.addWidget(save_button)
        layout = QVBoxLayout(self)
        layout.setContentsMargins(2, 2, 2, 2)
        layout.addLayout(bar)
        layout.addWidget(self.view)

        self.level_box.currentIndexChanged.connect(self._level_changed)
        self.frames_box.toggled.connect(lambda _: self._filter_changed())
        self.text_box.textChanged.connect(lambda _: self._filter_changed())
        self.pause_button.toggled.connect(self._pause)
        clear_button.clicked.connect(self.clear)
        save_button.clicked.connect(self._save_dialog)

        self.timer = QTimer(self)
        self.timer.setInterval(PULL_INTERVAL_MS)
        self.timer.timeout.connect(self.pull)
        self.timer.start()

    @property
    def level(self) -> LogLevel:
        return self.level_box.currentData()

    def set_level(self, level: LogLevel) -> None:
        self.level_box.setCurrentIndex(LEVELS.index(level))

    def shown_lines(self) -> list[str]:
        text = self.view.toPlainText()
        return text.splitlines() if text else []

    def pull(self) -> None:
        """Append the entries that arrived since the last pull (unless paused)."""
        if self.paused:
            return
        entries = self.buffer.since(self._next_serial)
        if not entries:
            return
        self._next_serial = entries[-1].serial + 1
        lines = [e.format() for e in entries if self.filter.accepts(e)]
        if lines:
            self.view.appendPlainText("\n".join(lines))

    def _rebuild(self) -> None:
        entries = self.buffer.entries()
        self._next_serial = entries[-1].serial + 1 if entries else self._next_serial
        lines = [e.format() for e in entries if self.filter.accepts(e)][-MAX_LINES:]
        self.view.setPlainText("\n".join(lines))
        self.view.moveCursor(self.view.textCursor().MoveOperation.End)

    def _filter_changed(self) -> None:
        self.filter = LogFilter(self.level, self.text_box.text(), self.frames_box.isChecked())
        self._rebuild()

    def _level_changed(self) -> None:
        self._filter_changed()
        self.levelChosen.emit(self.level)

    def _pause(self, paused: bool) -> None:
        self.paused = paused
        self.pause_button.setText("Resume" if paused else "Pause")
        if not paused:
            self.pull()

    def clear(self) -> None:
        self.buffer.clear()
        self.view.clear()

    def save(self, path: str) -> None:
        try:
            count = save_entries([e for e in self.buffer.entries() if self.filter.accepts(e)],
                                 path)
        except OSError as exc:
            self.message.emit(f"cannot save the log to {path}: {exc.strerror or exc}")
            return
        self.message.emit(f"saved {count} log lines to {path}")

    def _save_dialog(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save log", "workbench-log.txt",
                                              "Text (*.txt);;All files (*)")
        if path:
            self.save(path)
