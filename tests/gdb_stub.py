"""A GDB server on 127.0.0.1 whose memory is a byte store, for tests of ``gdb://`` links.

It answers ``qSupported``, ``?``, ``m`` reads and ``M`` writes from ``memory`` (address -> byte,
unset bytes read as 0) and ``D``, as a probe reading a running core would (``halt=0``); every
packet it received is kept in ``received``. Any test directory can import it (``tests/`` is on
the path through its conftest).
"""

from __future__ import annotations

import socket
import threading

from firmware_bridge.gdbremote import frame_packet


class MemoryStub:
    """A GDB server over ``memory``; ``url`` is its ``gdb://`` URL with ``halt=0``."""

    def __init__(self) -> None:
        self.memory: dict[int, int] = {}
        self.received: list[bytes] = []
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.url = f"gdb://127.0.0.1:{self.port}?halt=0"
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def reply(self, payload: bytes) -> bytes:
        if payload.startswith(b"qSupported"):
            return b"PacketSize=1000"
        if payload == b"?":
            return b"S05"
        if payload.startswith(b"m"):
            address, length = (int(part, 16) for part in payload[1:].split(b","))
            return bytes(self.memory.get(address + i, 0) for i in range(length)).hex().encode()
        if payload.startswith(b"M"):
            head, data = payload[1:].split(b":", 1)
            address = int(head.split(b",")[0], 16)
            for i, byte in enumerate(bytes.fromhex(data.decode())):
                self.memory[address + i] = byte
            return b"OK"
        return b"OK" if payload == b"D" else b""

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.server.accept()
            except OSError:
                return
            with conn:
                self._session(conn)

    def _session(self, conn: socket.socket) -> None:
        buffer = b""
        while True:
            try:
                data = conn.recv(65536)
            except OSError:
                return
            if not data:
                return
            buffer += data
            while True:
                buffer = buffer.lstrip(b"+-")
                end = buffer.find(b"#")
                if not buffer.startswith(b"$") or end < 0 or len(buffer) < end + 3:
                    break
                payload, buffer = buffer[1:end], buffer[end + 3:]
                self.received.append(payload)
                conn.sendall(b"+" + frame_packet(self.reply(payload)))

    def close(self) -> None:
        self.server.close()
