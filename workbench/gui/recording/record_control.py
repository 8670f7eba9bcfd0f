"""The main window's recording controls: the Record button, its status, opening recordings.

``RecordControl`` owns the window's ``LiveRecorder`` while the *Record* toggle is on: a red dot
with the elapsed time and the file's size in the status bar. The file is named after the
moment it started and the firmware, in the folder the user chose (``RecordPlace``: *Recording
folder and name…* in the File menu and in the Record button's menu, kept in the settings).
Turning it off closes the file on a thread of its own (the columnar cache is assembled then:
a long recording takes seconds) and says where it went. A full disk ends the recording at
once with a message that stays on screen, keeping what was written. It also opens
recordings offline (File › Open recording…, a ``.mcap`` dropped on the window) in
``RecordingWindow``s it keeps.
"""

from __future__ import annotations

import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

from PySide6.QtCore import QObject, QTimer, Signal
from PySide6.QtGui import QAction
from PySide6.QtWidgets import QDialog, QFileDialog, QLabel

from workbench.model.recorder import LiveRecorder
from workbench.record import NotARecording, RecordingError, open_recording
from workbench.record.tap import TappedStore

from .record_settings import RecordPlace, RecordSettingsDialog
from .recording_window import RecordingWindow

if TYPE_CHECKING:
    from workbench.gui.main_window import MainWindow

POLL_MS = 250
RUNS_KEY = "recording/runs"  # whether the Tuning tab's runs are recorded


def size_text(n: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if n < 1000 or unit == "GB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n} B"


class RecordControl(QObject):
    stopped = Signal(str)  # what became of the recording, once its file is closed

    def __init__(self, window: MainWindow) -> None:
        super().__init__(window)
        self.window = window
        self.place = RecordPlace()
        self.recorder: LiveRecorder | None = None
        self.views: list[RecordingWindow] = []
        self.last_path: Path | None = None
        self.last_error: str | None = None
        self._closing: threading.Thread | None = None
        self.action = QAction("● Record", window, checkable=True)
        self.action.setToolTip("record what the plots and the watch list acquire, the log and "
                               "the commands sent, to an MCAP file")
        self.action.toggled.connect(self.set_recording)
        self.status = QLabel("")
        self.status.setVisible(False)
        self.open_action = QAction("Open &recording…", window)
        self.open_action.triggered.connect(self._open_dialog)
        self.runs_action = QAction("Record the Tuning tab's runs", window, checkable=True)
        self.runs_action.setToolTip("while recording: each live push or step run joins the "
                                    "recording, headless runs and auto-tune evaluations are "
                                    "saved beside it")
        self.runs_action.setChecked(self.place.settings.value(RUNS_KEY, "true") != "false")
        self.runs_action.toggled.connect(
            lambda on: self.place.settings.setValue(RUNS_KEY, "true" if on else "false"))
        self.place_action = QAction("Recording &folder and name…", window)
        self.place_action.triggered.connect(self.place_dialog)
        self.dialog: RecordSettingsDialog | None = None
        self._show_place()
        self.timer = QTimer(self)
        self.timer.setInterval(POLL_MS)
        self.timer.timeout.connect(self.poll)

    # ----- where to -----
    @property
    def directory(self) -> Path:
        """The folder the Record button records to (kept in the settings)."""
        return self.place.directory

    @directory.setter
    def directory(self, folder: str | Path | None) -> None:
        self.place.set(folder, self.place.pattern)
        self._show_place()

    def firmware_name(self) -> str | None:
        info = self.window.connection.info
        hello = info.hello if info is not None else None
        return (getattr(hello, "firmware_name", "") or None) if hello is not None else None

    def next_path(self) -> Path:
        """The file the next recording goes to: the folder, the pattern, the firmware."""
        return self.place.next_path(self.firmware_name())

    def place_dialog(self) -> RecordSettingsDialog:
        """The folder and file-name dialog (non-modal; kept when accepted)."""
        dialog = RecordSettingsDialog(self.place, self.firmware_name(), self.window)
        dialog.finished.connect(lambda result: self._show_place()
                                if result == QDialog.DialogCode.Accepted else None)
        dialog.finished.connect(dialog.deleteLater)
        self.dialog = dialog
        dialog.open()
        return dialog

    def _show_place(self) -> None:
        self.action.setStatusTip(f"record to {self.directory} as {self.place.pattern}.mcap")

    # ----- recording -----
    @property
    def recording(self) -> bool:
        return self.recorder is not None

    def set_recording(self, on: bool) -> None:
        if on and self.recorder is None:
            self.start()
        elif not on and self.recorder is not None:
            self.stop()

    def start(self, path: str | Path | None = None) -> Path | None:
        """Start recording (to ``path``, or a new file in ``directory``); the file, or None
        (said in the status bar) when it cannot be created."""
        if self._closing is not None:
            self._closing.join()  # the previous file is still being closed
        store = self.window.plots.store
        if not isinstance(store, TappedStore):
            raise TypeError("the plots' store cannot be recorded (install_recording first)")
        path = self.next_path() if path is None else Path(path)
        plots = self.window.plots
        recorder = LiveRecorder(self.window.connection, store, path,
                                dividers=lambda: {s.path: s.divider
                                                  for s in plots.state.channel_specs()},
                                log=self.window.log)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            recorder.start()
        except OSError as exc:
            self._set_checked(False)
            self.window.show_message(f"not recording: {path}: {exc.strerror or exc}")
            return None
        self.recorder = recorder
        self.last_path, self.last_error = path, None
        self._set_checked(True)
        self.status.setStyleSheet("color: #c62828; font-weight: bold;")
        self.status.setVisible(True)
        self.poll()
        self.timer.start()
        self.window.show_message(f"recording to {path}")
        return path

    def stop(self, *, wait: bool = False) -> None:
        """Stop recording; the file is closed on a thread (``wait``: here, now)."""
        recorder, self.recorder = self.recorder, None
        self.timer.stop()
        self._set_checked(False)
        if recorder is None:
            return
        self.status.setText(f"● closing {recorder.path.name}…")
        box: dict[str, Any] = {}

        def close() -> None:
            try:
                stats = recorder.stop()
                box["text"] = (f"recorded {stats.samples} samples "
                               f"({size_text(stats.bytes_written)}) to {recorder.path}"
                               + (f"; {stats.dropped} came too fast and were not written"
                                  if stats.dropped else ""))
            except RecordingError as exc:
                box["error"] = str(exc)

        self._closing = threading.Thread(target=close, name="recording-close", daemon=True)
        self._closing.start()
        if wait:
            self._closing.join()
            self._closed(box)
            return

        def check() -> None:
            if self._closing is not None and self._closing.is_alive():
                QTimer.singleShot(50, check)
            else:
                self._closed(box)

        QTimer.singleShot(50, check)

    def _closed(self, box: dict[str, Any]) -> None:
        self._closing = None
        error = box.get("error") or self.last_error
        text = f"recording stopped: {error}" if error else box.get("text", "")
        self.last_error = error
        if error:
            self.status.setStyleSheet("color: white; background: #c62828; padding: 0 4px;")
            self.status.setText(f"■ {error}")
            self.window._set_warnings([*self.window.warnings, text])
        else:
            self.status.setVisible(False)
        self.window.show_message(text)
        self.stopped.emit(text)

    def poll(self) -> None:
        recorder = self.recorder
        if recorder is None:
            return
        error = recorder.poll()
        if error is not None:  # a full disk: stop now, say why where it stays seen
            self.last_error = error
            self.stop()
            return
        seconds = int(recorder.elapsed_s)
        dropped = recorder.dropped
        self.status.setText(f"● REC {seconds // 60:02d}:{seconds % 60:02d}  "
                            f"{size_text(recorder.bytes_written)}"
                            + (f"  {dropped} samples not written (too fast)" if dropped else ""))

    def watch_read(self, entry_ids: list[int]) -> None:
        """The watch list has just read these entries: record their values."""
        recorder = self.recorder
        if recorder is None:
            return
        watch = self.window.watch.model.watch
        entries = [watch.by_id(i) for i in entry_ids]
        recorder.watch_read([e for e in entries if e is not None])

    # ----- the Tuning tab's runs -----
    def run_added(self, run: Any) -> None:
        """A Tuning run finished: into the recording (or beside it), when one is running."""
        recorder = self.recorder
        if recorder is None or not self.runs_action.isChecked():
            return
        self.window.show_message(recorder.record_run(run))

    def job_starting(self, job: dict[str, Any]) -> None:
        """A Tuning background job starts: an auto-tune saves its evaluations beside."""
        recorder = self.recorder
        if recorder is None or not self.runs_action.isChecked() or job.get("kind") != "tune":
            return
        job["record_dir"] = str(recorder.tune_dir())

    def _set_checked(self, on: bool) -> None:
        self.action.blockSignals(True)
        self.action.setChecked(on)
        self.action.blockSignals(False)

    # ----- opening recordings -----
    def open(self, path: str | Path) -> RecordingWindow | None:
        """Open a recording in a window of its own; None (said) when it cannot be read."""
        try:
            recording = open_recording(path)
        except (OSError, NotARecording) as exc:
            self.window.show_message(f"not opened: {exc}")
            return None
        view = RecordingWindow(recording)
        self.views.append(view)
        view.show()
        return view

    def _open_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self.window, "Open a recording",
                                              str(self.directory),
                                              "MCAP recordings (*.mcap);;All files (*)")
        if path:
            self.open(path)

    def shutdown(self) -> None:
        """The window closes: a recording in progress is closed (and waited for)."""
        if self.recorder is not None:
            self.stop(wait=True)
        elif self._closing is not None:
            self._closing.join()
        for view in self.views:
            view.close()
        self.views = []
