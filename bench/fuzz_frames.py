"""Corrupted frames over TCP into the POSIX firmware: the link half of ``bench/fuzz_link.py``.

Valid request frames of the commands that change nothing (HELLO, STATUS_GET, MEM_REGIONS,
READ_MEM, READ_MANY, PARAM_COUNT/INFO/GET, STREAM_INFO, an unknown command) are corrupted (bit
flips, bytes replaced, inserted or deleted, truncation, a wrong LEN or CRC, stray SOF and ESC
bytes, two frames spliced, plain noise) and sent in batches on one raw TCP connection. The
Python decoder, run over the same bytes, says which of them still form a valid frame; a mutant
that is valid but for a command that would change the target is drawn again, so the firmware's
state (and so the oracle) stays put. After each batch a HELLO probe must come back with the
same reply as before, and the firmware must have answered exactly the frames the Python decoder
accepted: otherwise the batch counts as ``wrong`` (the two decoders disagree), a dead process
as ``crash`` and a probe without reply as ``hang``; each such batch is kept (hex) for replay.
Every other frame is a ``clean`` error: refused, and the firmware serves on.
"""

from __future__ import annotations

import contextlib
import random
import socket
import struct
import subprocess
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from firmware_bridge.codec import FrameDecoder, encode_frame

HELLO, READ_MEM, READ_MANY, STATUS_GET, MEM_REGIONS = 0x01, 0x02, 0x04, 0x06, 0x07
PARAM_COUNT, PARAM_INFO, PARAM_GET, STREAM_INFO = 0x10, 0x11, 0x12, 0x33
UNKNOWN = 0x5E
# Requests that only read: a mutant decoding as one of these may be sent as it is.
SAFE = {HELLO, READ_MEM, READ_MANY, STATUS_GET, MEM_REGIONS, PARAM_COUNT, PARAM_INFO, PARAM_GET,
        STREAM_INFO, UNKNOWN}
REPLY_FLAG, ERROR_REPLY = 0x80, 0xFF
PROBE_SEQ = 0xA5


@dataclass
class Tally:
    """Outcome counts of one fuzz part, and the first inputs that went wrong."""

    name: str
    tried: int = 0
    clean: int = 0
    crash: int = 0
    hang: int = 0
    wrong: int = 0
    seconds: float = 0.0
    examples: list[str] = field(default_factory=list)

    def add(self, outcome: str, example: str = "") -> None:
        setattr(self, outcome, getattr(self, outcome) + 1)
        if outcome != "clean" and example and len(self.examples) < 5:
            self.examples.append(f"{outcome}: {example}")

    @property
    def ok(self) -> bool:
        return self.crash == 0 and self.hang == 0 and self.wrong == 0

    def line(self) -> str:
        return (f"{self.name:<28} tried {self.tried:>7}  clean error {self.clean:>7}  crash "
                f"{self.crash}  hang {self.hang}  wrong {self.wrong}  ({self.seconds:.1f} s)")


class _Link:
    """One raw TCP connection to the firmware, with the Python decoder on what comes back."""

    def __init__(self, url: str, timeout: float) -> None:
        host, _, port = url.removeprefix("socket://").rpartition(":")
        self.sock = socket.create_connection((host, int(port)), timeout=timeout)
        self.sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        self.decoder = FrameDecoder()
        self.timeout = timeout

    def close(self) -> None:
        self.sock.close()

    def send(self, data: bytes) -> None:
        self.sock.sendall(data)

    def until_probe(self) -> tuple[list[Any], Any]:
        """Frames received up to the probe's reply, and that reply (None on timeout)."""
        seen: list[Any] = []
        deadline = time.monotonic() + self.timeout
        while time.monotonic() < deadline:
            self.sock.settimeout(max(0.01, deadline - time.monotonic()))
            try:
                chunk = self.sock.recv(65536)
            except TimeoutError:
                break
            if not chunk:
                raise ConnectionError("the firmware closed the connection")
            for frame in self.decoder.feed(chunk):
                if frame.cmd == HELLO | REPLY_FLAG and frame.data[:1] == bytes([PROBE_SEQ]):
                    return seen, frame
                seen.append(frame)
        return seen, None


def _templates(hello: bytes) -> list[tuple[int, bytes]]:
    # Reads stay inside the anchor (fw_identity, 28 bytes): a read past a global is a known
    # abort of the ASan build (issue 17, item 2), not what this fuzzes.
    address_size = hello[5]
    anchor = struct.unpack_from("<Q", hello, 14)[0]
    at = anchor.to_bytes(address_size, "little")
    return [
        (HELLO, b""), (STATUS_GET, b""), (MEM_REGIONS, b""), (PARAM_COUNT, b""),
        (STREAM_INFO, b""), (UNKNOWN, b"\x01\x02"),
        (READ_MEM, at + struct.pack("<H", 4)), (READ_MEM, at + struct.pack("<H", 24)),
        (READ_MANY, b"\x02" + at + struct.pack("<H", 4) + at + struct.pack("<H", 2)),
        (PARAM_INFO, struct.pack("<H", 0)), (PARAM_GET, struct.pack("<H", 3)),
    ]


def mutate(rng: random.Random, frame: bytes, other: bytes) -> bytes:
    """One corrupted version of the stuffed frame ``frame`` (``other``: a second frame)."""
    data = bytearray(frame)
    kind = rng.randrange(11)
    if kind == 0:  # bit flips
        for _ in range(rng.randint(1, 8)):
            i = rng.randrange(1, len(data))
            data[i] ^= 1 << rng.randrange(8)
    elif kind == 1:  # bytes replaced
        for _ in range(rng.randint(1, 4)):
            data[rng.randrange(1, len(data))] = rng.randrange(256)
    elif kind == 2:  # bytes inserted
        i = rng.randrange(1, len(data) + 1)
        data[i:i] = bytes(rng.randrange(256) for _ in range(rng.randint(1, 8)))
    elif kind == 3 and len(data) > 2:  # bytes deleted
        i = rng.randrange(1, len(data) - 1)
        del data[i : i + rng.randint(1, 4)]
    elif kind == 4:  # truncated
        data = data[: rng.randrange(1, len(data))]
    elif kind == 5:  # CRC wrong
        data[-1] ^= rng.randrange(1, 256)
    elif kind == 6:  # LEN says something else
        lengths = (0, 1, 3, 5, 0x7D7D, 0xFFFF, rng.randrange(65536))
        data[1:3] = struct.pack("<H", rng.choice(lengths))
    elif kind == 7:  # stray SOF or a bad escape inside
        i = rng.randrange(1, len(data) + 1)
        data[i:i] = rng.choice((b"\x7e", b"\x7d", b"\x7d\x7e", b"\x7d\x00", b"\x7d\x7d"))
    elif kind == 8:  # spliced into a second frame
        data = data[: rng.randrange(1, len(data))] + other[rng.randrange(1, len(other)) :]
    elif kind == 9:  # noise, sometimes long
        data = b"\x7e" + bytes(rng.randrange(256) for _ in range(rng.choice((3, 9, 40, 300))))
    else:  # an oversized announced frame
        data = b"\x7e" + struct.pack("<H", 0xFFF0) + bytes(rng.randrange(256) for _ in range(20))
    return bytes(data)


def fuzz_frames(
    start: Callable[[], Any], count: int, *, seed: int = 1, batch: int = 40,
    timeout: float = 5.0, log: Callable[[str], None] = print,
) -> Tally:
    """Send ``count`` corrupted frames to firmware started by ``start()`` (``.url``,
    ``.process``); restart it after a crash and carry on."""
    tally = Tally("corrupted frames over TCP")
    rng = random.Random(seed)
    began = time.monotonic()
    firmware, link, hello = _connect(start, timeout)
    templates = _templates(hello)
    max_payload = struct.unpack_from("<H", hello, 2)[0]
    probe = encode_frame(HELLO, PROBE_SEQ)
    seq = 0
    while tally.tried < count:
        sent, expected = bytearray(), 0
        size = min(batch, count - tally.tried)
        for _ in range(size):
            while True:
                seq = (seq + 1) % 0x80  # below PROBE_SEQ: the probe's reply is unambiguous
                cmd, data = rng.choice(templates)
                other = encode_frame(rng.choice(templates)[0], seq)
                mutant = mutate(rng, encode_frame(cmd, seq, data), other)
                # Every mutant starts with SOF, which resets the decoder: judged on its own.
                valid = FrameDecoder(max_payload).feed(mutant)
                if all(f.cmd in SAFE for f in valid):
                    break
            expected += len(valid)
            sent += mutant
        tally.tried += size
        outcome, why = _run_batch(link, firmware, bytes(sent), probe, expected, hello)
        if outcome == "clean":
            tally.clean += size
            continue
        tally.add(outcome, f"{why}; batch {bytes(sent).hex()}")
        tally.clean += size - 1
        log(f"frames: {outcome} after {tally.tried} ({why})")
        link.close()
        if hasattr(firmware, "stop"):
            firmware.stop()
        firmware, link, hello = _connect(start, timeout)
    link.close()
    tally.seconds = time.monotonic() - began
    return tally


def _connect(start: Callable[[], Any], timeout: float) -> tuple[Any, _Link, bytes]:
    firmware = start()
    link = _Link(firmware.url, timeout)
    link.send(encode_frame(HELLO, PROBE_SEQ))
    _, reply = link.until_probe()
    if reply is None:
        raise RuntimeError(f"{firmware.url}: no answer to the first HELLO")
    return firmware, link, reply.data[2:]


def _run_batch(
    link: _Link, firmware: Any, sent: bytes, probe: bytes, expected: int, hello: bytes
) -> tuple[str, str]:
    try:
        link.send(sent + probe)
        seen, reply = link.until_probe()
    except OSError as exc:
        seen, reply = [], None
        # A sanitiser prints its report before the process ends; still running: judged below.
        with contextlib.suppress(subprocess.TimeoutExpired):
            firmware.process.wait(timeout=5)
        if firmware.process.poll() is None:
            return "wrong", f"connection dropped ({exc}) while the firmware runs"
    if firmware.process.poll() is not None:
        return "crash", f"firmware exited with {firmware.process.poll()}"
    if reply is None:
        return "hang", "no reply to the HELLO probe"
    if reply.data[2:] != hello:
        return "wrong", "HELLO probe answered differently"
    replies = [f for f in seen if f.cmd == ERROR_REPLY or REPLY_FLAG < f.cmd < 0xE0]
    if len(replies) != expected:
        return "wrong", f"{len(replies)} replies to {expected} frame(s) the Python decoder accepts"
    return "clean", ""
