"""A memory target over the GDB Remote Serial Protocol (``gdb://HOST:PORT``).

It lets the workbench inspect any firmware, with no driver of ours on the target, through a
GDB server: QEMU's gdbstub, OpenOCD, pyOCD or a J-Link GDB server. Only memory is offered
(``m``/``M`` packets, with checksums and ``+``/``-`` acknowledgements, the packet size from
``qSupported``): the variable tree, the watch list and polled plots work; streaming,
parameters and logs do not: ``capabilities`` says so, and those parts of ``api.LinkTarget``
are ``None``.

Halting: QEMU's gdbstub halts the guest while it serves a packet and swallows one sent while
the guest runs. So by default (``halt=1``) every access interrupts the target (``\\x03``, then
the stop reply), reads or writes, and continues it (``c``): between polls the firmware keeps
running, and a read-many or masked write sees one consistent, halted snapshot. Real probes
(OpenOCD, pyOCD, J-Link in background mode) read Cortex-M memory through the debug port while
the core runs; with ``gdb://HOST:PORT?halt=0`` the target is never halted or resumed, and
accesses go straight out. ``close()`` detaches (``D``), which leaves the target running.
Opened with the ELF, the target also learns its ``load_bias`` (``gdb_offsets``): non-zero for a
position-independent host process under ``gdbserver``, 0 for a firmware at its link addresses.
"""

from __future__ import annotations

import contextlib
import re
import socket
import threading
import time
from collections.abc import Iterator, Sequence
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

from .api import ByteOrder
from .errors import LinkError, ProtocolError, RemoteError, RequestTimeout
from .memory_only import MemoryOnlyTarget
from .protocol import Status

DEFAULT_PACKET_SIZE = 400  # what a stub that announces nothing must still accept
MAX_READ_CHUNK = 4096
ACK_RETRIES = 3
INTERRUPT = b"\x03"
_ERROR_REPLY = re.compile(rb"^E([0-9A-Fa-f]{2})$")
_STOP_REPLY_PREFIXES = (b"S", b"T")
_EXIT_REPLY_PREFIXES = (b"W", b"X")


def checksum(payload: bytes) -> bytes:
    """Two lowercase hex digits of the byte sum modulo 256."""
    return b"%02x" % (sum(payload) & 0xFF)


def escape_binary(data: bytes) -> bytes:
    """Escape ``$``, ``#``, ``}`` and ``*`` as ``}`` + byte XOR 0x20."""
    out = bytearray()
    for byte in data:
        if byte in b"$#}*":
            out += bytes((0x7D, byte ^ 0x20))
        else:
            out.append(byte)
    return bytes(out)


def decode_packet_data(data: bytes) -> bytes:
    """Undo binary escapes and run-length encoding (``X*N`` repeats X N-29 more times)."""
    out = bytearray()
    i = 0
    while i < len(data):
        byte = data[i]
        if byte == 0x7D:
            if i + 1 >= len(data):
                raise ProtocolError("GDB packet ends inside an escape")
            out.append(data[i + 1] ^ 0x20)
            i += 2
        elif byte == 0x2A:  # '*'
            if not out or i + 1 >= len(data):
                raise ProtocolError("GDB packet has a run-length marker with nothing to repeat")
            out += bytes((out[-1],)) * (data[i + 1] - 29)
            i += 2
        else:
            out.append(byte)
            i += 1
    return bytes(out)


def frame_packet(payload: bytes) -> bytes:
    return b"$" + payload + b"#" + checksum(payload)


class RspConnection:
    """Packets over one TCP connection: framing, checksums, acknowledgements. Not thread-safe."""

    def __init__(self, sock: socket.socket, *, timeout: float, name: str) -> None:
        self._sock = sock
        self._buffer = bytearray()
        self.timeout = timeout
        self.name = name
        self.checksum_errors = 0
        self.resends = 0
        self.closed = False

    @classmethod
    def connect(cls, host: str, port: int, *, timeout: float) -> RspConnection:
        name = f"gdb://{host}:{port}"
        try:
            sock = socket.create_connection((host, port), timeout=timeout)
        except OSError as exc:
            raise LinkError(f"cannot open {name}: {exc.strerror or exc}") from exc
        sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        return cls(sock, timeout=timeout, name=name)

    # --- bytes ---------------------------------------------------------------------------

    def _fill(self, deadline: float) -> None:
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            raise RequestTimeout(f"{self.name}: no answer within {self.timeout:g} s")
        self._sock.settimeout(remaining)
        try:
            chunk = self._sock.recv(65536)
        except TimeoutError:
            raise RequestTimeout(f"{self.name}: no answer within {self.timeout:g} s") from None
        except OSError as exc:
            raise self._lost(exc) from exc
        if not chunk:
            raise self._lost(None)
        self._buffer += chunk

    def _lost(self, exc: OSError | None) -> LinkError:
        self.close()
        reason = f"{exc.strerror or exc}" if exc is not None else "connection closed by the stub"
        return LinkError(f"{self.name}: link lost: {reason}")

    def send_raw(self, data: bytes) -> None:
        if self.closed:
            raise LinkError(f"{self.name}: link closed")
        try:
            self._sock.sendall(data)
        except OSError as exc:
            raise self._lost(exc) from exc

    # --- packets -------------------------------------------------------------------------

    def send_packet(self, payload: bytes) -> None:
        """Send one packet and wait for its ``+`` (resending on ``-``)."""
        wire = frame_packet(payload)
        for _ in range(ACK_RETRIES + 1):
            self.send_raw(wire)
            ack = self._read_ack()
            if ack == b"+":
                return
            self.resends += 1
        raise ProtocolError(f"{self.name}: packet {payload[:16]!r} refused {ACK_RETRIES + 1} times")

    def _read_ack(self) -> bytes:
        deadline = time.monotonic() + self.timeout
        while True:
            i = 0
            while i < len(self._buffer):
                byte = self._buffer[i]
                if byte in b"+-":
                    del self._buffer[i]
                    return bytes((byte,))
                if byte == 0x24:  # '$'
                    # A packet ahead of the acknowledgement (the target stopped on its own just
                    # as we sent): step over it, it stays in the buffer for read_packet.
                    end = self._buffer.find(b"#", i)
                    if end < 0 or len(self._buffer) < end + 3:
                        break
                    i = end + 3
                    continue
                del self._buffer[i]  # noise between packets
            self._fill(deadline)

    def read_packet(self) -> bytes:
        """The next packet's decoded data; a bad checksum is answered with ``-``."""
        deadline = time.monotonic() + self.timeout
        while True:
            start = self._buffer.find(b"$")
            if start < 0:
                self._buffer.clear()
                self._fill(deadline)
                continue
            end = self._buffer.find(b"#", start)
            if end < 0 or len(self._buffer) < end + 3:
                self._fill(deadline)
                continue
            data = bytes(self._buffer[start + 1 : end])
            received = bytes(self._buffer[end + 1 : end + 3]).lower()
            del self._buffer[: end + 3]
            if received != checksum(data):
                self.checksum_errors += 1
                self.send_raw(b"-")
                continue
            self.send_raw(b"+")
            return decode_packet_data(data)

    def transact(self, payload: bytes) -> bytes:
        self.send_packet(payload)
        return self.read_packet()

    def close(self) -> None:
        self.closed = True
        with contextlib.suppress(OSError):
            self._sock.close()


class GdbRemoteTarget(MemoryOnlyTarget):
    """A memory-only target over a GDB server; see the module docstring. Thread-safe."""

    def __init__(
        self,
        connection: RspConnection,
        *,
        byte_order: ByteOrder = "little",
        address_size: int = 4,
        halt: bool = True,
        url: str = "",
    ) -> None:
        super().__init__(byte_order, address_size)
        self._conn = connection
        self.halt = halt
        self.url = url or connection.name
        self._lock = threading.RLock()
        self._running = False
        self._closed = False
        self.packet_size = DEFAULT_PACKET_SIZE
        self.stop_reason = b""
        self.elf_path: Path | None = None
        self.map_path: Path | None = None
        self.features: set[bytes] = set()  # what qSupported announced ("qXfer:auxv:read+")
        # Added to ELF addresses: where the server's process was loaded (``load_offsets``).
        self.load_bias = 0
        try:
            self._negotiate()
        except BaseException:
            connection.close()
            raise

    def _negotiate(self) -> None:
        # QEMU stops a running guest on the first packet and answers T02 ahead of the reply;
        # _reply steps over such stop replies.
        reply = self._reply(b"qSupported:swbreak+;hwbreak+")
        for feature in reply.split(b";"):
            self.features.add(feature)
            if feature.startswith(b"PacketSize="):
                try:
                    self.packet_size = int(feature.split(b"=", 1)[1], 16)
                except ValueError:
                    raise ProtocolError(f"{self.url}: bad qSupported reply {reply!r}") from None
        self.stop_reason = self._conn.transact(b"?")
        if self.stop_reason[:1] in _EXIT_REPLY_PREFIXES:
            raise LinkError(f"{self.url}: the target has exited ({self.stop_reason.decode()})")
        if self.halt:
            # A stub halts the target when a debugger attaches; let the firmware run on.
            self._resume()

    # --- MemoryTarget --------------------------------------------------------------------

    @property
    def max_payload(self) -> int:
        # An ``m`` reply carries two hex digits per byte plus "$", "#" and the checksum.
        return max(16, min(MAX_READ_CHUNK, (self.packet_size - 4) // 2))

    @property
    def alive(self) -> bool:
        return not self._closed and not self._conn.closed

    def read_memory(self, address: int, length: int) -> bytes:
        if length < 0:
            raise ValueError(f"negative length {length}")
        if length == 0:
            return b""
        with self._access():
            return self._read(address, length)

    def write_memory(self, address: int, data: bytes) -> None:
        data = bytes(data)
        if not data:
            return
        with self._access():
            self._write(address, data)

    def read_many(self, ranges: Sequence[tuple[int, int]]) -> list[bytes]:
        """All ranges in one halt, so they form one consistent snapshot."""
        ranges = [(int(a), int(n)) for a, n in ranges]
        if any(n < 0 for _, n in ranges):
            raise ValueError("negative length in read_many")
        with self._access():
            results = []
            for index, (address, length) in enumerate(ranges):
                try:
                    results.append(self._read(address, length) if length else b"")
                except RemoteError as exc:
                    exc.request_index = index
                    raise
            return results

    def masked_write(self, address: int, value: bytes, mask: bytes) -> bytes:
        """Read, merge and write while halted (atomic for the firmware); return the result."""
        value, mask = bytes(value), bytes(mask)
        if len(value) != len(mask) or not 1 <= len(value) <= 8:
            raise ValueError("value and mask must have the same length, 1 to 8 bytes")
        with self._access():
            old = self._read(address, len(value))
            new = bytes((o & ~m & 0xFF) | (v & m) for o, v, m in zip(old, value, mask, strict=True))
            self._write(address, new)
            return self._read(address, len(value))

    def query(self, request: bytes) -> bytes:
        """One request packet and its (decoded) reply, with the target halted as for a read."""
        with self._access():
            return self._reply(request)

    # --- halting around accesses ---------------------------------------------------------

    @contextlib.contextmanager
    def _access(self) -> Iterator[None]:
        with self._lock:
            if self._closed:
                raise LinkError(f"{self.url}: link closed")
            if not self.halt:
                yield
                return
            self._interrupt()
            try:
                yield
            finally:
                if not self._conn.closed:
                    self._resume()

    def _interrupt(self) -> None:
        if not self._running:
            return
        self._conn.send_raw(INTERRUPT)
        while True:
            reply = self._conn.read_packet()
            if reply[:1] in _STOP_REPLY_PREFIXES:
                break
            if reply[:1] in _EXIT_REPLY_PREFIXES:
                self._conn.close()
                raise LinkError(f"{self.url}: the target has exited ({reply.decode()})")
            # Anything else is console output ("O...") or a late reply: not the stop yet.
        self._running = False
        self.stop_reason = reply

    def _resume(self) -> None:
        self._conn.send_packet(b"c")  # no reply until the target stops again
        self._running = True

    # --- packets ---------------------------------------------------------------------------

    def _check_address(self, address: int, length: int) -> None:
        top = 1 << (8 * self._address_size)
        if address < 0 or address + length > top:
            raise RemoteError(
                Status.OUT_OF_RANGE,
                f"{length} bytes at {address:#x} do not fit a {self._address_size}-byte address",
            )

    def _reply(self, request: bytes) -> bytes:
        """Send a request to the halted target; skip stray stop replies while waiting."""
        self._conn.send_packet(request)
        while True:
            reply = self._conn.read_packet()
            if reply[:1] in _STOP_REPLY_PREFIXES:
                continue
            return reply

    def _read(self, address: int, length: int) -> bytes:
        self._check_address(address, length)
        out = bytearray()
        chunk = self.max_payload
        for offset in range(0, length, chunk):
            size = min(chunk, length - offset)
            reply = self._reply(b"m%x,%x" % (address + offset, size))
            self._raise_on_error(reply, f"read of {size} bytes at {address + offset:#x}")
            try:
                data = bytes.fromhex(reply.decode("ascii"))
            except (UnicodeDecodeError, ValueError):
                raise ProtocolError(f"{self.url}: bad m reply {reply[:32]!r}") from None
            if not data or len(data) > size:
                raise ProtocolError(
                    f"{self.url}: m reply of {len(data)} bytes, asked for {size}"
                )
            # A stub may answer with fewer bytes (up to a region's end); ask for the rest.
            out += data
            if len(data) < size:
                out += self._read(address + offset + len(data), size - len(data))
        return bytes(out)

    def _write(self, address: int, data: bytes) -> None:
        self._check_address(address, len(data))
        # Hex doubles the size; leave room for "M", the address, the length and framing.
        chunk = max(1, (self.packet_size - 32) // 2)
        for offset in range(0, len(data), chunk):
            part = data[offset : offset + chunk]
            reply = self._reply(b"M%x,%x:" % (address + offset, len(part)) + part.hex().encode())
            self._raise_on_error(reply, f"write of {len(part)} bytes at {address + offset:#x}")
            if reply != b"OK":
                raise ProtocolError(f"{self.url}: bad M reply {reply[:32]!r}")

    def _raise_on_error(self, reply: bytes, what: str) -> None:
        match = _ERROR_REPLY.match(reply)
        if match:
            code = int(match.group(1), 16)
            raise RemoteError(
                Status.OUT_OF_RANGE, f"{self.url}: {what} refused by the stub (E{code:02X})",
                bytes((code,)),
            )
        if reply == b"":
            raise ProtocolError(f"{self.url}: the stub does not support this request ({what})")

    # --- life cycle ------------------------------------------------------------------------

    def close(self) -> None:
        """Detach, leaving the target running."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            if not self._conn.closed:
                with contextlib.suppress(LinkError, ProtocolError):
                    if self._running:
                        self._interrupt()
                    self._conn.send_packet(b"D")
                    self._conn.read_packet()
            self._conn.close()


def parse_gdb_url(url: str) -> tuple[str, int, bool]:
    """``gdb://HOST:PORT[?halt=0|1]`` -> (host, port, halt)."""
    parts = urlsplit(url)
    if parts.scheme != "gdb" or not parts.hostname or parts.port is None:
        raise LinkError(f"cannot open {url}: expected gdb://HOST:PORT")
    halt = True
    for key, values in parse_qs(parts.query).items():
        if key != "halt" or values[-1] not in ("0", "1"):
            raise LinkError(f"cannot open {url}: unknown option {key}={values[-1]} (halt=0|1)")
        halt = values[-1] == "1"
    return parts.hostname, parts.port, halt


def open_gdb_target(
    url: str,
    *,
    timeout: float = 2.0,
    byte_order: ByteOrder | None = None,
    address_size: int | None = None,
    elf: str | Path | None = None,
) -> GdbRemoteTarget:
    """Connect to a GDB server; byte order and address size come from ``elf`` if given."""
    host, port, halt = parse_gdb_url(url)
    if elf is not None:
        elf_order, elf_size = elf_layout(elf)
        byte_order = byte_order or elf_order
        address_size = address_size or elf_size
    connection = RspConnection.connect(host, port, timeout=timeout)
    target = GdbRemoteTarget(
        connection, byte_order=byte_order or "little", address_size=address_size or 4,
        halt=halt, url=url,
    )
    if elf is not None:
        from .gdb_offsets import load_bias

        target.elf_path = Path(elf)
        try:
            target.load_bias = load_bias(target, elf)
        except BaseException:
            target.close()
            raise
        candidate = Path(elf).with_suffix(".map")
        target.map_path = candidate if candidate.is_file() else None
    return target


def elf_layout(path: str | Path) -> tuple[ByteOrder, int]:
    """(byte order, address size) of an ELF file, from its header."""
    from elftools.common.exceptions import ELFError
    from elftools.elf.elffile import ELFFile

    try:
        with open(path, "rb") as stream:
            elf = ELFFile(stream)
            order: ByteOrder = "little" if elf.little_endian else "big"
            return order, elf.elfclass // 8
    except (OSError, ELFError) as exc:
        raise LinkError(f"cannot read ELF {path}: {exc}") from exc
