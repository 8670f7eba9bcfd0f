"""The firmware's unsolicited LOG and STATUS messages: subscriptions and the log and status parts.

The request engine's reader thread hands every LOG and STATUS message to its subscriptions
(``Subscription``: a callback on the reader thread, or a queue to poll). ``LogClient`` (a
target's ``log`` part) sets the firmware's log level and subscribes to LOG messages;
``StatusClient`` (its ``status`` part) asks for a STATUS record, sets the period of the
periodic ones and keeps the last seen.
"""

from __future__ import annotations

import logging
import queue
from collections.abc import Callable
from typing import TYPE_CHECKING

from .errors import BadReply
from .protocol import Command, LogLevel, LogMessage, StatusRecord

if TYPE_CHECKING:
    from .engine import RequestEngine

log = logging.getLogger(__name__)

Notification = LogMessage | StatusRecord


class Subscription:
    """Receives LOG and/or STATUS messages: by ``callback`` (reader thread) or in ``queue``."""

    def __init__(
        self,
        engine: RequestEngine,
        callback: Callable[[Notification], None] | None,
        *,
        logs: bool,
        status: bool,
        maxsize: int,
    ) -> None:
        self._engine = engine
        self.callback = callback
        self.logs = logs
        self.status = status
        self.queue: queue.Queue[Notification] = queue.Queue(maxsize)
        self.dropped = 0

    def wants(self, item: Notification) -> bool:
        return self.logs if isinstance(item, LogMessage) else self.status

    def deliver(self, item: Notification) -> None:
        if self.callback is not None:
            try:
                self.callback(item)
            except Exception:  # a subscriber's bug must not kill the link's reader
                log.exception("subscriber callback failed")
            return
        try:
            self.queue.put_nowait(item)
        except queue.Full:
            self.dropped += 1

    def get(self, timeout: float | None = None) -> Notification | None:
        """The next message, or ``None`` after ``timeout`` seconds."""
        try:
            return self.queue.get(timeout=timeout)
        except queue.Empty:
            return None

    def close(self) -> None:
        self._engine.unsubscribe(self)

    def __enter__(self) -> Subscription:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class LogClient:
    """The firmware's log over one request engine (SET_LOG_LEVEL, LOG messages)."""

    def __init__(self, engine: RequestEngine) -> None:
        self._engine = engine

    def set_level(self, level: LogLevel | int | str) -> None:
        """Messages below ``level`` are not even sent (``ValueError`` for an unknown level)."""
        reply = self._engine.request(Command.SET_LOG_LEVEL, bytes([int(LogLevel.parse(level))]))
        if reply:
            raise BadReply("SET_LOG_LEVEL", f"reply carries {len(reply)} byte(s), expected none")

    def subscribe(self, callback: Callable[[LogMessage], None] | None = None, *,
                  maxsize: int = 10_000) -> Subscription:
        """LOG messages to ``callback`` (reader thread), or queued in the subscription."""
        return self._engine.subscribe(callback, logs=True, status=False,  # type: ignore[arg-type]
                                      maxsize=maxsize)


class StatusClient:
    """The firmware's status over one request engine (STATUS_GET, SET_STATUS_PERIOD)."""

    def __init__(self, engine: RequestEngine) -> None:
        self._engine = engine

    @property
    def last(self) -> StatusRecord | None:
        """The last STATUS record seen, asked for or periodic; ``None`` before the first."""
        return self._engine.last_status

    def get(self) -> StatusRecord:
        record = StatusRecord.decode(self._engine.request(Command.STATUS_GET))
        self._engine.last_status = record
        return record

    def set_period(self, period_ms: int) -> int:
        """Ask for STATUS every ``period_ms`` (0 stops); returns the period applied."""
        if not 0 <= period_ms <= 0xFFFF:
            raise ValueError(f"status period {period_ms} ms out of range 0..65535")
        reply = self._engine.request(Command.SET_STATUS_PERIOD, period_ms.to_bytes(2, "little"))
        if len(reply) != 2:
            raise BadReply("SET_STATUS_PERIOD", f"reply of {len(reply)} byte(s), expected 2")
        return int.from_bytes(reply, "little")

    def subscribe(self, callback: Callable[[StatusRecord], None] | None = None, *,
                  maxsize: int = 10_000) -> Subscription:
        """STATUS messages to ``callback`` (reader thread), or queued in the subscription."""
        return self._engine.subscribe(callback, logs=False, status=True,  # type: ignore[arg-type]
                                      maxsize=maxsize)
