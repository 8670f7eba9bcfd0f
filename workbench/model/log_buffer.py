"""The protocol log's store: firmware messages, frames and workbench events, bounded in memory.

Any thread may ``append``; the window pulls what is new with ``since(serial)`` on a timer, so
a flood of frames costs one redraw per tick rather than one signal per frame. The buffer keeps
the newest ``capacity`` entries and counts what it dropped. ``LogFilter`` decides what is shown
(minimum level, text, whether frames are included) and is applied by the view, so changing it
never loses an entry.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from firmware_bridge.protocol import LogLevel

DEFAULT_CAPACITY = 20_000

KIND_FIRMWARE = "firmware"  # a LOG message from the firmware
KIND_FRAME = "frame"  # a frame seen on the wire
KIND_EVENT = "workbench"  # something the workbench itself reports (connected, errors)


@dataclass(frozen=True, slots=True)
class LogEntry:
    serial: int  # position in the stream, strictly increasing
    timestamp: float  # time.time() when appended
    kind: str
    level: LogLevel
    text: str
    cycle: int | None = None  # the firmware's control cycle, for firmware messages

    def format(self) -> str:
        clock = time.strftime("%H:%M:%S", time.localtime(self.timestamp))
        millis = int(self.timestamp * 1000) % 1000
        cycle = f" cycle {self.cycle}" if self.cycle is not None else ""
        return f"{clock}.{millis:03d} {self.level.name.lower():7} {self.kind:9}{cycle} {self.text}"


@dataclass(frozen=True, slots=True)
class LogFilter:
    """What the log view shows: entries at ``level`` or above (frames count as debug)."""

    level: LogLevel = LogLevel.INFO
    text: str = ""
    show_frames: bool = True

    def accepts(self, entry: LogEntry) -> bool:
        if entry.kind == KIND_FRAME:
            # Frames are debug detail: shown at the debug level, when frames are wanted.
            if not self.show_frames or self.level > LogLevel.DEBUG:
                return False
        elif entry.level < self.level:
            return False
        return not self.text or self.text.lower() in entry.text.lower()


class LogBuffer:
    """Thread-safe ring of ``LogEntry``; see the module docstring."""

    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        if capacity < 1:
            raise ValueError(f"log capacity must be at least 1, got {capacity}")
        self._entries: deque[LogEntry] = deque(maxlen=capacity)
        self._lock = threading.Lock()
        self._next = 0
        self.dropped = 0

    @property
    def capacity(self) -> int:
        return self._entries.maxlen or 0

    def append(
        self, kind: str, level: LogLevel | int, text: str, cycle: int | None = None
    ) -> LogEntry:
        try:
            level = LogLevel(level)
        except ValueError:  # a level this workbench does not know: show it, as an error
            level = LogLevel.ERROR
        with self._lock:
            entry = LogEntry(self._next, time.time(), kind, level, text, cycle)
            self._next += 1
            if len(self._entries) == self._entries.maxlen:
                self.dropped += 1
            self._entries.append(entry)
        return entry

    def since(self, serial: int) -> list[LogEntry]:
        """Entries with ``serial >= serial`` still held, oldest first."""
        with self._lock:
            if not self._entries or self._entries[-1].serial < serial:
                return []
            first = self._entries[0].serial
            start = max(0, serial - first)
            return list(self._entries)[start:]

    def entries(self) -> list[LogEntry]:
        with self._lock:
            return list(self._entries)

    def clear(self) -> None:
        with self._lock:
            self._entries.clear()

    def __len__(self) -> int:
        with self._lock:
            return len(self._entries)


def save_entries(entries: Iterable[LogEntry], path: str | Path) -> int:
    """Write entries as text lines; returns how many. ``OSError`` if the file cannot be written."""
    count = 0
    with open(path, "w", encoding="utf-8") as out:
        for entry in entries:
            out.write(entry.format() + "\n")
            count += 1
    return count
