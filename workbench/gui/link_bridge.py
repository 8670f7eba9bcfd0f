"""Carries the link worker's events into the GUI thread as Qt signals.

``LinkBridge`` is the worker's ``LinkListener``. The worker calls it on its own thread; the
bridge only emits signals, and because the bridge lives in the GUI thread Qt queues them, so
every slot runs in the GUI thread. ``run`` submits a job with a GUI-thread callback that gets
``(result, error)``: the window asks, never waits.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from PySide6.QtCore import QObject, Qt, Signal

from workbench.model.link_worker import JobFunction, LinkInfo, LinkState, LinkWorker

JobCallback = Callable[[Any, BaseException | None], None]


class LinkBridge(QObject):
    stateChanged = Signal(object, str)  # LinkState, message
    connected = Signal(object)  # LinkInfo
    _finished = Signal(object, object, object)  # callback, result, error

    def __init__(self, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.worker: LinkWorker | None = None
        self.info: LinkInfo | None = None
        self.state = LinkState.DISCONNECTED
        self._finished.connect(self._deliver, Qt.ConnectionType.QueuedConnection)
        self.connected.connect(self._remember)
        self.stateChanged.connect(self._remember_state)

    # ----- LinkListener (worker thread) -----
    def link_state(self, state: LinkState, message: str) -> None:
        self.stateChanged.emit(state, message)

    def link_connected(self, info: LinkInfo) -> None:
        self.connected.emit(info)

    def job_done(self, token: object, result: Any, error: BaseException | None) -> None:
        if token is not None:
            self._finished.emit(token, result, error)

    # ----- GUI thread -----
    def run(self, fn: JobFunction, callback: JobCallback | None = None,
            key: str | None = None) -> None:
        if self.worker is None:
            raise RuntimeError("LinkBridge.run before a worker was attached")
        self.worker.submit(fn, callback, key)

    def _deliver(self, callback: JobCallback, result: Any, error: BaseException | None) -> None:
        callback(result, error)

    def _remember(self, info: LinkInfo) -> None:
        self.info = info

    def _remember_state(self, state: LinkState, message: str) -> None:
        self.state = state
        if state is not LinkState.CONNECTED:
            self.info = None
