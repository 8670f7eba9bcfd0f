"""Small peers for the URL registry's tests: a firmware on a pseudo-terminal, a GDB stub.

``PtyPeer`` opens a pseudo-terminal and answers HELLO and READ_MEM on its master side, so the
registry's serial scheme opens a real device path (the slave). ``GdbStub`` is a GDB server on
127.0.0.1 whose memory is a byte store (``m`` and ``M`` packets, nothing else).
"""

from __future__ import annotations

import contextlib
import os
import socket
import struct
import threading

from scripted_peer import HELLO_PAYLOAD

from firmware_bridge.codec import FrameDecoder, encode_frame
from firmware_bridge.gdbremote import frame_packet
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


class GdbStub:
    """A GDB server over a byte store; unset bytes read as 0."""

    def __init__(self) -> None:
        self.memory: dict[int, int] = {}
        self._server = socket.create_server(("127.0.0.1", 0))
        self.url = f"gdb://127.0.0.1:{self._server.getsockname()[1]}?halt=0"
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _answer(self, packet: bytes) -> bytes:
        if packet.startswith(b"qSupported"):
            return b"PacketSize=400"
        if packet == b"?":
            return b"S05"
        if packet.startswith(b"m"):
            address, length = (int(part, 16) for part in packet[1:].split(b","))
            return bytes(self.memory.get(address + i, 0) for i in range(length)).hex().encode()
        if packet.startswith(b"M"):
            head, data = packet[1:].split(b":", 1)
            address = int(head.split(b",")[0], 16)
            for i, byte in enumerate(bytes.fromhex(data.decode())):
                self.memory[address + i] = byte
            return b"OK"
        return b"OK" if packet == b"D" else b""

    def _serve(self) -> None:
        try:
            conn, _ = self._server.accept()
        except OSError:
            return
        buffer = b""
        with conn:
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
                    packet, buffer = buffer[1:end], buffer[end + 3 :]
                    conn.sendall(b"+" + frame_packet(self._answer(packet)))

    def close(self) -> None:
        self._server.close()
