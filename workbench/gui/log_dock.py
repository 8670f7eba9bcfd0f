"""The protocol log dock: firmware messages, decoded frames and workbench events.

The view pulls new entries from the shared ``LogBuffer`` on a timer (a flood of frames costs
one append per tick), shows those the ``LogFilter`` accepts and keeps at most ``MAX_LINES``
lines. The level selector filters what is shown and also sets the firmware's own log level,
so debug messages are only sent when someone looks at them. Frames show in columns (time,
direction, command, sequence, length, status, decoded fields); the frames the target sends by
itself many times a second (``PERIODIC_COMMANDS``) are summarised once a second ("STREAM_DATA
×100/s") unless *each frame* is ticked. New lines never move the view a user has scrolled
away from the end, sideways or up.
"""

from __future__ import annotations

from PySide6.QtCore import QTimer, Signal
from PySide6.QtGui import QFont, QFontDatabase
from PySide6.QtWidgets import (
    QCheckBox,
    QComboBox,
    QFileDialog,
    QHBoxLayout,
    QLineEdit,
    QPlainTextEdit,
    QPushButton,
    QVBoxLayout,
    QWidget,
)

from workbench.model.frame_tap import PERIODIC_COMMANDS, frame_direction_and_command
from workbench.model.log_buffer import KIND_FRAME, LogBuffer, LogEntry, LogFilter, save_entries
from workbench.model.records import LogLevel

MAX_LINES = 5000
PULL_INTERVAL_MS = 100
SUMMARY_S = 1.0  # periodic frames: one line per command and direction this often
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
        # Periodic frames counted since their last summary line: (direction, command) ->
        # [count, first timestamp, the last entry].
        self._periodic: dict[tuple[str, str], list] = {}

        self.level_box = QComboBox()
        for level in LEVELS:
            self.level_box.addItem(level.name.lower(), level)
        self.level_box.setCurrentIndex(LEVELS.index(self.filter.level))
        self.level_box.setToolTip("show messages of this priority and above; also sets the "
                                  "firmware's log level")
        self.frames_box = QCheckBox("frames")
        self.frames_box.setChecked(self.filter.show_frames)
        self.frames_box.setToolTip("show the decoded frames exchanged with the target "
                                   "(at the debug level)")
        self.each_box = QCheckBox("each")
        self.each_box.setToolTip("show every periodic frame (STREAM_DATA, STATUS) instead of "
                                 "one summary line a second")
        self.text_box = QLineEdit()
        self.text_box.setPlaceholderText("filter text")
        self.text_box.setMinimumWidth(60)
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
        bar.addWidget(self.level_box)  # its tooltip names it: a label would cost the width
        bar.addWidget(self.frames_box)
        bar.addWidget(self.each_box)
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
        self.each_box.toggled.connect(lambda _: self._filter_changed())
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
        lines = self._lines(entries)
        if lines:
            self._append_keeping_view("\n".join(lines))

    def _lines(self, entries: list[LogEntry]) -> list[str]:
        lines = []
        for entry in entries:
            if not self.filter.accepts(entry):
                continue
            if entry.kind == KIND_FRAME and not self.each_box.isChecked():
                key = frame_direction_and_command(entry.text)
                if key[1] in PERIODIC_COMMANDS:
                    lines.extend(self._count_periodic(key, entry))
                    continue
            lines.append(entry.format())
        return lines

    def _count_periodic(self, key: tuple[str, str], entry: LogEntry) -> list[str]:
        counted = self._periodic.setdefault(key, [0, entry.timestamp, entry])
        counted[0] += 1
        counted[2] = entry
        elapsed = entry.timestamp - counted[1]
        if elapsed < SUMMARY_S:
            return []
        del self._periodic[key]
        rate = counted[0] / elapsed
        direction, command = key
        summary = LogEntry(entry.serial, entry.timestamp, entry.kind, entry.level,
                           f"{direction} {command} ×{rate:.0f}/s  (latest: "
                           f"{entry.text[len(direction) + 1:].strip()})")
        return [summary.format()]

    def _append_keeping_view(self, text: str) -> None:
        vertical = self.view.verticalScrollBar()
        horizontal = self.view.horizontalScrollBar()
        at_end = vertical.value() >= vertical.maximum()
        top, left = vertical.value(), horizontal.value()
        self.view.appendPlainText(text)
        # appendPlainText follows the end only when the view was there; whatever it does,
        # the user's place stays: up in the history, and sideways always.
        if not at_end:
            vertical.setValue(top)
        horizontal.setValue(left)

    def _rebuild(self) -> None:
        entries = self.buffer.entries()
        self._next_serial = entries[-1].serial + 1 if entries else self._next_serial
        self._periodic.clear()
        lines = self._lines(entries)[-MAX_LINES:]
        self.view.setPlainText("\n".join(lines))
        # To the last line, at its start: the end of a long line would scroll the view sideways.
        self.view.moveCursor(self.view.textCursor().MoveOperation.End)
        self.view.moveCursor(self.view.textCursor().MoveOperation.StartOfLine)
        self.view.horizontalScrollBar().setValue(0)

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
