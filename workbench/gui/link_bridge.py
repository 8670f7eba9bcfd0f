"""Carries the connection's events and call results into the GUI thread as Qt signals.

``LinkBridge`` subscribes to a ``Connection`` and becomes the place its ``done`` callbacks run:
the connection calls it on the link thread (or an experiment's), the bridge only emits
signals, and because it lives in the GUI thread Qt queues them, so every slot and every
callback runs in the GUI thread. The panels call the connection's typed methods
(``bridge.connection``) and read the last ``info`` and ``state`` here: the window asks, never
waits, and never sees a target.
"""

from __future__ import annotations

from typing import Any

from PySide6.QtCore import QObject, Qt, Signal

from workbench.model.connection import Connection, Done
from workbench.model.link_worker import LinkInfo, LinkState


class LinkBridge(QObject):
    stateChanged = Signal(object, str)  # LinkState, message
    connected = Signal(object)  # LinkInfo
    _finished = Signal(object, object, object)  # callback, result, error

    def __init__(self, connection: Connection, parent: QObject | None = None) -> None:
        super().__init__(parent)
        self.connection = connection
        self.info: LinkInfo | None = None
        self.state = LinkState.DISCONNECTED
        self._finished.connect(self._deliver, Qt.ConnectionType.QueuedConnection)
        self.connected.connect(self._remember)
        self.stateChanged.connect(self._remember_state)
        connection.deliver_with(self._queue)
        connection.subscribe(self)

    # ----- ConnectionListener (link thread) -----
    def link_state(self, state: LinkState, message: str) -> None:
        self.stateChanged.emit(state, message)

    def link_connected(self, info: LinkInfo) -> None:
        self.connected.emit(info)

    def _queue(self, callback: Done, result: Any, error: BaseException | None) -> None:
        self._finished.emit(callback, result, error)

    # ----- GUI thread -----
    def _deliver(self, callback: Done, result: Any, error: BaseException | None) -> None:
        callback(result, error)

    def _remember(self, info: LinkInfo) -> None:
        self.info = info

    def _remember_state(self, state: LinkState, message: str) -> None:
        self.state = state
        if state is not LinkState.CONNECTED:
            self.info = None
