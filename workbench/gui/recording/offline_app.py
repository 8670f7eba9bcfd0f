"""``workbench gui run.mcap``: a recording opened offline in a window of its own, no target.

``run_offline`` builds the ``QApplication`` and a ``RecordingWindow`` for the file (an error
message and status 2 when it is no recording), and like the live window can save a capture
after ``quit_after`` seconds and exit, for the docs and for smoke tests.
"""

from __future__ import annotations

import sys

from PySide6.QtCore import QTimer
from PySide6.QtWidgets import QApplication

from workbench.record import NotARecording, open_recording

from .recording_window import RecordingWindow


def run_offline(path: str, *, screenshot: str | None = None,
                quit_after: float | None = None) -> int:
    try:
        recording = open_recording(path)
    except (OSError, NotARecording) as exc:
        print(f"workbench: {exc}", file=sys.stderr)
        return 2
    app = QApplication.instance() or QApplication(sys.argv[:1])
    app.setApplicationName("Firmware Workbench")
    window = RecordingWindow(recording)
    window.show()
    if quit_after is not None:
        def finish() -> None:
            if screenshot and not window.grab().save(screenshot):
                print(f"workbench: cannot save screenshot {screenshot}", file=sys.stderr)
            window.close()
            app.quit()

        QTimer.singleShot(int(quit_after * 1000), finish)
    return int(app.exec())
