"""A firmware on a pseudo-terminal, for the URL registry's serial scheme.

``PtyPeer`` opens a pseudo-terminal and answers HELLO and READ_MEM on its master side, so the
registry's serial scheme opens a real device path (the slave).
"""

from __future__ import annotations

import contextlib
import os
import struct
import threading

from scripted_peer import HELLO_PAYLOAD

from firmware_bridge.codec import FrameDecoder, encode_frame
from firmware_bridge.protocol import Command, Status

MEMORY_BASE = 0x1000


class PtyPeer:
    """A firmware with memory at 0x1000..0x10FF (bytes 0..255) on a pseudo-terminal."""

    def __init__(self) -> None:
        import tty

        self._master, slave = os.openpty()
        tty.setraw(slave)  # no line discipline: the frames' bytes must pass as they are
        self.device = os.ttyname(slave)
        self._slave = slave
        self._seq = 0
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        decoder = FrameDecoder()
        while True:
            try:
                data = os.read(self._master, 4096)
            except OSError:
                return
            if not data:
                return
            for frame in decoder.feed(data):
                if frame.cmd == Command.HELLO:
                    body = bytes([frame.seq, Status.OK]) + HELLO_PAYLOAD
                elif frame.cmd == Command.READ_MEM:
                    address, length = struct.unpack("<IH", frame.data)
                    offset = address - MEMORY_BASE
                    body = bytes([frame.seq, Status.OK]) + bytes(
                        (offset + i) & 0xFF for i in range(length))
                else:
                    body = bytes([frame.seq, Status.UNKNOWN_COMMAND])
                with contextlib.suppress(OSError):
                    os.write(self._master, encode_frame(frame.cmd | 0x80, self._seq, body))
                self._seq = (self._seq + 1) & 0xFF

    def close(self) -> None:
        for fd in (self._master, self._slave):
            with contextlib.suppress(OSError):
                os.close(fd)
