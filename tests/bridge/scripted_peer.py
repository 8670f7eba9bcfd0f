"""A scripted protocol peer on a real TCP socket, for the Target's request machinery.

The real firmware answers every request promptly and in order, so it cannot show whether the
Target copes with replies that are lost, late, out of order or replaced by FRAME_ERROR. This
peer answers HELLO and READ_MEM (from a byte array) and lets a test decide, per request,
what happens: answer, ignore, answer after a delay, send FRAME_ERROR, or hang up.
"""

from __future__ import annotations

import contextlib
import socket
import struct
import threading
import time
from collections.abc import Callable

from firmware_bridge.codec import FrameDecoder, encode_frame
from firmware_bridge.protocol import Command, Message, Status

Action = str  # "answer", "ignore", "frame_error", "close", "delay:SECONDS" or "gap:FRAMES"


def _text(s: str) -> bytes:
    return bytes([len(s)]) + s.encode()


HELLO_PAYLOAD = (
    struct.pack("<HHBBIIQ", 1, 256, 0, 4, 10000, 0b11, 0x1000)
    + bytes([2, 0xBE, 0xEF])
    + _text("scripted-peer")
    + _text("9.9")
    + _text("anchor")
)


class ScriptedPeer:
    """Listens on 127.0.0.1; ``script(cmd, nth)`` returns the action for each request."""

    def __init__(self, script: Callable[[int, int], Action] | None = None) -> None:
        self.memory = bytearray(range(256)) * 16  # addresses 0x1000..0x1FFF
        self.script = script or (lambda cmd, nth: "answer")
        self.received: list[tuple[int, int]] = []  # (cmd, seq) of every request
        self._server = socket.create_server(("127.0.0.1", 0))
        self.url = f"socket://127.0.0.1:{self._server.getsockname()[1]}"
        self._conn: socket.socket | None = None
        self._seq = 0
        self._counts: dict[int, int] = {}
        self._send_lock = threading.Lock()
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _send(self, cmd: int, data: bytes) -> None:
        with self._send_lock:
            frame = encode_frame(cmd, self._seq, data)
            self._seq = (self._seq + 1) & 0xFF
            if self._conn is not None:
                with contextlib.suppress(OSError):
                    self._conn.sendall(frame)

    def _reply(self, cmd: int, seq: int, payload: bytes) -> None:
        if cmd == Command.HELLO:
            body = bytes([seq, Status.OK]) + HELLO_PAYLOAD
        elif cmd == Command.READ_MEM:
            address, length = struct.unpack("<IH", payload)
            offset = address - 0x1000
            if offset < 0 or offset + length > len(self.memory):
                body = bytes([seq, Status.OUT_OF_RANGE])
            else:
                body = bytes([seq, Status.OK]) + bytes(self.memory[offset : offset + length])
        else:
            body = bytes([seq, Status.UNKNOWN_COMMAND])
        self._send(cmd | 0x80, body)

    def _serve(self) -> None:
        try:
            conn, _ = self._server.accept()
        except OSError:
            return
        self._conn = conn
        decoder = FrameDecoder()
        while True:
            try:
                data = conn.recv(4096)
            except OSError:
                return
            if not data:
                return
            for frame in decoder.feed(data):
                self.received.append((frame.cmd, frame.seq))
                nth = self._counts.get(frame.cmd, 0)
                self._counts[frame.cmd] = nth + 1
                action = self.script(frame.cmd, nth)
                if action == "answer":
                    self._reply(frame.cmd, frame.seq, frame.data)
                elif action == "frame_error":
                    self._send(Message.FRAME_ERROR, bytes([Status.BAD_CRC]) + bytes(8))
                elif action == "close":
                    self.close()
                    return
                elif action.startswith("gap:"):  # as if FRAMES frames had been lost
                    with self._send_lock:
                        self._seq = (self._seq + int(action.split(":", 1)[1])) & 0xFF
                    self._reply(frame.cmd, frame.seq, frame.data)
                elif action.startswith("delay:"):
                    delay = float(action.split(":", 1)[1])
                    args = (frame.cmd, frame.seq, frame.data)
                    threading.Timer(delay, self._reply, args).start()

    def close(self) -> None:
        conn, self._conn = self._conn, None
        if conn is not None:
            with contextlib.suppress(OSError):
                conn.shutdown(socket.SHUT_RDWR)
            conn.close()
        self._server.close()

    def wait_for_requests(self, count: int, timeout: float = 5.0) -> bool:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if len(self.received) >= count:
                return True
            time.sleep(0.005)
        return False
