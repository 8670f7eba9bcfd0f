"""A pass-through pyserial port that decodes the frames crossing it, for the protocol log.

``TappedPort`` wraps the port a ``Target`` talks through and feeds a copy of every byte read
and written into its own ``FrameDecoder`` per direction, so the log shows the frames exactly
as they went over the wire (command, sequence number, length) without the bridge having to
offer a hook. ``describe_frame`` turns one frame into a short line of text.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from firmware_bridge.codec import Frame, FrameDecoder
from firmware_bridge.protocol import (
    ERROR_REPLY,
    REPLY_FLAG,
    Command,
    LogLevel,
    Message,
    status_name,
)

FrameCallback = Callable[[str, Frame], None]  # direction "tx" or "rx", the frame


class TappedPort:
    """Delegates everything to ``port``; reports decoded frames to ``on_frame``."""

    def __init__(self, port: Any, on_frame: FrameCallback) -> None:
        self._port = port
        self._on_frame = on_frame
        self._rx = FrameDecoder()
        self._tx = FrameDecoder()

    # Target sets the read timeout on the port it gets; it must reach the real one.
    @property
    def timeout(self) -> float | None:
        return self._port.timeout

    @timeout.setter
    def timeout(self, value: float | None) -> None:
        self._port.timeout = value

    @property
    def in_waiting(self) -> int:
        return self._port.in_waiting

    def read(self, size: int = 1) -> bytes:
        data = self._port.read(size)
        if data:
            self._report("rx", self._rx, data)
        return data

    def write(self, data: bytes) -> int | None:
        written = self._port.write(data)
        self._report("tx", self._tx, bytes(data))
        return written

    def close(self) -> None:
        self._port.close()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._port, name)

    def _report(self, direction: str, decoder: FrameDecoder, data: bytes) -> None:
        try:
            frames = decoder.feed(data)
        except Exception:  # the log must never break the link it watches
            decoder.reset()
            return
        for frame in frames:
            self._on_frame(direction, frame)


def command_name(cmd: int) -> str:
    """The protocol name of a command, reply or message number."""
    if cmd == ERROR_REPLY:
        return "ERROR_REPLY"
    for enum_type in (Message, Command):
        try:
            return enum_type(cmd).name
        except ValueError:
            pass
    if cmd & REPLY_FLAG:
        try:
            return Command(cmd & ~REPLY_FLAG).name + " reply"
        except ValueError:
            pass
    return f"command {cmd:#04x}"


#: Widths of the frame line's columns: direction, command, sequence, length, status.
FRAME_COLUMNS = (7, 22, 8, 9, 24)


def describe_frame(direction: str, frame: Frame) -> str:
    """One line in columns: direction, command, SEQ, data length, the reply's status, then
    the decoded fields worth seeing (a log line's text, the first data bytes)."""
    arrow = "PC → FW" if direction == "tx" else "FW → PC"
    data = frame.data
    status = ""
    summary = ""
    if frame.cmd & REPLY_FLAG and frame.cmd < 0xE0 and len(data) >= 2:
        status = f"reqseq={data[0]} status={status_name(data[1])}"
    elif frame.cmd == Message.LOG and len(data) >= 5:
        level = data[0]
        name = LogLevel(level).name.lower() if level <= LogLevel.OFF else str(level)
        text = data[5:].decode("utf-8", "replace")
        summary = f"level={name} cycle={int.from_bytes(data[1:5], 'little')} {text!r}"
    elif frame.cmd == Message.STATUS and len(data) >= 4:
        summary = f"cycle={int.from_bytes(data[0:4], 'little')}"
    if len(data) and frame.cmd != Message.LOG:
        shown = data[:16].hex(" ")
        summary = (summary + "  " if summary else "") + f"[{shown}{' …' if len(data) > 16 else ''}]"
    cells = (arrow, command_name(frame.cmd), f"seq={frame.seq}", f"len={len(data)}", status)
    line = "".join(f"{cell:<{width}} " for cell, width in zip(cells, FRAME_COLUMNS, strict=True))
    return (line + summary).rstrip()


#: Frames the target sends by itself, many a second: the log summarises them per second.
PERIODIC_COMMANDS = frozenset({"STREAM_DATA", "STATUS"})


def frame_direction_and_command(line: str) -> tuple[str, str]:
    """The direction and command columns of a ``describe_frame`` line."""
    width = FRAME_COLUMNS[0] + 1
    return line[:FRAME_COLUMNS[0]], line[width:width + FRAME_COLUMNS[1]].strip()

