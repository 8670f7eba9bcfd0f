"""Recordings in the window: the Record button, and recordings opened offline.

``install_recording(window)`` is the main window's one call: it gives the plots a store that
can be recorded (``TappedStore``), puts *Record* in the menu bar's row (its menu: the folder
and file name) and its red dot in the status bar, *Open recording…* and *Recording folder and
name…* in the File menu, makes a ``.mcap`` dropped on the window open, and records the watch
list's reads and the Tuning tab's runs while recording. It returns the ``RecordControl``.
``RecordingWindow`` is a recording opened offline (also what ``workbench gui run.mcap`` shows).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from PySide6.QtCore import QEvent, QObject
from PySide6.QtWidgets import QMenu, QToolButton

from workbench.record.tap import TappedStore

from .record_control import RecordControl
from .recording_window import RecordingWindow, recording_urls

if TYPE_CHECKING:
    from workbench.gui.main_window import MainWindow

__all__ = ["RecordControl", "RecordingWindow", "install_recording"]


class _Drops(QObject):
    """Opens the ``.mcap`` files dropped anywhere on the window that takes no such drop."""

    def __init__(self, control: RecordControl) -> None:
        super().__init__(control)
        self.control = control

    def eventFilter(self, watched: QObject, event: QEvent) -> bool:
        kind = event.type()
        if kind in (QEvent.Type.DragEnter, QEvent.Type.DragMove) and \
                recording_urls(event.mimeData()):  # type: ignore[attr-defined]
            event.acceptProposedAction()  # type: ignore[attr-defined]
            return True
        if kind == QEvent.Type.Drop:
            urls = recording_urls(event.mimeData())  # type: ignore[attr-defined]
            if urls:
                event.acceptProposedAction()  # type: ignore[attr-defined]
                for url in urls:
                    self.control.open(url)
                return True
        return False


def install_recording(window: MainWindow) -> RecordControl:
    """Add the recording controls to ``window`` (before it connects); see the module."""
    window.plots.store = TappedStore()  # still empty: nothing acquired before this
    control = RecordControl(window)
    button = window.add_link_action(control.action)
    menu = QMenu(button)
    menu.addAction(control.place_action)
    menu.addAction(control.runs_action)
    button.setMenu(menu)
    button.setPopupMode(QToolButton.ToolButtonPopupMode.MenuButtonPopup)
    window.statusBar().addPermanentWidget(control.status)
    file_menu = window.menuBar().actions()[0].menu()
    separator = next((a for a in file_menu.actions() if a.isSeparator()), None)
    file_menu.insertAction(separator, control.open_action)
    file_menu.insertAction(separator, control.place_action)
    model = window.watch.model
    apply = model.apply

    def apply_and_record(plan: Any, data: list[bytes]) -> None:
        apply(plan, data)
        control.watch_read(list(plan.ids))

    model.apply = apply_and_record  # the watch list's reads, recorded while recording
    window.tuning.run_added.connect(control.run_added)  # and the Tuning tab's runs
    window.tuning.job_hooks.append(control.job_starting)
    window.setAcceptDrops(True)
    control.drops = _Drops(control)
    window.installEventFilter(control.drops)
    return control
