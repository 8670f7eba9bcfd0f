"""The window's sessions: what is saved (target, watch list, plots, log level, layout, window
size), restoring one, the session files and the fresh start. A mixin of ``MainWindow``; the
last session is written when the window closes (``MainWindow.closeEvent``)."""

from __future__ import annotations

import base64
from pathlib import Path
from typing import Any

from PySide6.QtCore import QByteArray
from PySide6.QtWidgets import QFileDialog

from workbench.model import session_file
from workbench.model.link_worker import LinkSettings
from workbench.model.records import LogLevel
from workbench.model.session_file import SessionError, SessionState

# Bumped when the docks change: a layout saved by an older window is not applied to this one
# (it would put the panels where they no longer belong); the default layout stays instead.
LAYOUT_VERSION = 2


def _b64(data: QByteArray) -> str:
    return base64.b64encode(bytes(data.data())).decode("ascii")


def _unb64(text: str) -> QByteArray:
    try:
        return QByteArray(base64.b64decode(text.encode("ascii"), validate=True))
    except ValueError:
        return QByteArray()


class WindowSessions:
    """Session handling of ``MainWindow`` (which provides the panels and the link)."""

    link_settings: LinkSettings | None
    session_path: str | None
    watch: Any
    plots: Any
    log_panel: Any
    recent: Any

    def session_state(self) -> SessionState:
        settings = self.link_settings
        return SessionState(
            url=settings.url if settings else "sim://",
            elf=settings.elf if settings else None,
            map_path=settings.map_path if settings else None,
            baudrate=settings.baudrate if settings else None,
            watch=self.watch.model.watch.settings(),
            plots=self.plots.settings(),
            log_level=self.log_panel.level.name.lower(),
            watch_rate_hz=self.watch.rate,
            layout=_b64(self.saveState(LAYOUT_VERSION)),
            geometry=_b64(self.saveGeometry()),
        )

    def apply_session(self, state: SessionState, *, connect: bool = True) -> None:
        """Restore layout, watch list and log level, then connect to the session's target."""
        if state.geometry:
            self.restoreGeometry(_unb64(state.geometry))
            self.fit_to_screen()  # saved on a bigger screen than this one, perhaps
        if state.layout:
            self.restoreState(_unb64(state.layout), LAYOUT_VERSION)
        self.watch.model.restore(state.watch)
        self.plots.restore(state.plots)
        self.watch.set_rate(state.watch_rate_hz)
        try:
            self.log_panel.set_level(LogLevel.parse(state.log_level))
        except ValueError:
            self.show_message(f"session: unknown log level {state.log_level!r} ignored")
        if connect:
            self.connect_to(LinkSettings(state.url, state.elf, state.map_path,
                                         state.baudrate or LinkSettings("").baudrate))

    def save_session(self, path: str | Path) -> bool:
        try:
            session_file.save(self.session_state(), path)
        except OSError as exc:
            self.show_message(f"session not saved to {path}: {exc.strerror or exc}")
            return False
        self.session_path = str(path)
        self.recent.add("session", str(Path(path).resolve()))
        self.show_message(f"session saved to {path}")
        return True

    def open_session(self, path: str | Path, *, connect: bool = True) -> bool:
        try:
            state = session_file.load(path)
        except SessionError as exc:
            self.show_message(str(exc))
            self._set_warnings([str(exc)])
            return False
        self.session_path = str(path)
        if Path(path).resolve() != session_file.last_session_path().resolve():
            self.recent.add("session", str(Path(path).resolve()))
        self.apply_session(state, connect=connect)
        return True

    def fresh_session(self) -> None:
        """Forget the watch list, the plots and the layout; the link stays as it is."""
        self.watch.model.restore([])
        self.plots.restore({})
        self.reset_layout()
        self.session_path = None
        self.show_message("fresh session: watch list, plots and layout back to the start")

    def _open_session_dialog(self) -> None:
        path, _ = QFileDialog.getOpenFileName(self, "Open session", "",
                                              "Sessions (*.json);;All files (*)")
        if path:
            self.open_session(path)

    def _save_session_dialog(self) -> None:
        path, _ = QFileDialog.getSaveFileName(self, "Save session",
                                              self.session_path or "session.json",
                                              "Sessions (*.json)")
        if path:
            self.save_session(path)
