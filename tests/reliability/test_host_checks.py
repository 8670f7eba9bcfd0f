"""The host trusts nothing: every reply is checked against its request and the handshake.

A lying peer on a real TCP socket answers HELLO honestly and, per test, one command with a
reply that is short, long, of the wrong parameter, of a count the table does not have, or
beyond HELLO's limits. Each must end in one ``BadReply`` (a ``ProtocolError``) that names the
command, never in values decoded from too few bytes or in a flood of requests.
"""

from __future__ import annotations

import contextlib
import socket
import struct
import threading
from collections.abc import Callable, Iterator

import pytest

from firmware_bridge.codec import FrameDecoder, encode_frame
from firmware_bridge.errors import BadReply, ProtocolError
from firmware_bridge.humanoid import MotionCommand, motion_for
from firmware_bridge.protocol import Command, Status
from firmware_bridge.schemes import open_target
from workbench.cli import main

pytestmark = pytest.mark.timeout(60)

MAX_PAYLOAD = 256
BASE = 0x1000
Handler = Callable[[bytes], tuple[int, bytes]]


def _text(s: str) -> bytes:
    return bytes([len(s)]) + s.encode()


HELLO = (struct.pack("<HHBBIIQ", 1, MAX_PAYLOAD, 0, 4, 10000, 0xFF, BASE)
         + bytes([0]) + _text("liar") + _text("1.0") + _text("anchor"))


def param_info(pid: int, name: str = "", *, extra: bytes = b"") -> bytes:
    name = name or f"p.{pid}"
    return (struct.pack("<HBB", pid, 6, 0) + struct.pack("<4i", 1, 0, 10, 1)
            + _text(name) + _text("") + _text("") + extra)


def stream_info(stream_max: int = 4, ranges_max: int = 32, record_max: int = MAX_PAYLOAD,
                states: int | None = None) -> bytes:
    head = struct.pack("<BBHII", stream_max, ranges_max, record_max, 100_000, 0)
    state = struct.pack("<BBHBHIII", 0, 0, 1, 1, 0, 0, 0, 0)
    return head + state * (stream_max if states is None else states)


class LyingPeer:
    """Answers every request from ``handlers`` (honest defaults); counts what it is asked."""

    def __init__(self, **overrides: Handler) -> None:
        self.memory = bytearray(range(256)) * 16
        self.asked: dict[int, int] = {}
        self.handlers: dict[int, Handler] = {
            Command.HELLO: lambda p: (Status.OK, HELLO),
            Command.READ_MEM: self._read,
            Command.WRITE_MEM: lambda p: (Status.OK, b""),
            Command.READ_MANY: self._read_many,
            Command.MEM_REGIONS: lambda p: (
                Status.OK, bytes([1]) + struct.pack("<II", BASE, 0x1000) + bytes([3])
                + _text("data")),
            Command.PARAM_COUNT: lambda p: (Status.OK, struct.pack("<H", 3)),
            Command.PARAM_INFO: self._param_info,
            Command.PARAM_GET: lambda p: (Status.OK, p[:2] + bytes([6]) + struct.pack("<i", 1)),
            Command.PARAM_SAVE: lambda p: (Status.OK, b""),
            Command.SET_LOG_LEVEL: lambda p: (Status.OK, b""),
            Command.STREAM_INFO: lambda p: (Status.OK, stream_info()),
            Command.STREAM_START: lambda p: (Status.OK, struct.pack("<I", 77)),
        }
        self.handlers.update({Command[name].value: h for name, h in overrides.items()})
        self._server = socket.create_server(("127.0.0.1", 0))
        self.url = f"socket://127.0.0.1:{self._server.getsockname()[1]}"
        self._conn: socket.socket | None = None
        self._seq = 0
        threading.Thread(target=self._serve, daemon=True).start()

    def _read(self, payload: bytes) -> tuple[int, bytes]:
        address, length = struct.unpack("<IH", payload)
        return Status.OK, bytes(self.memory[address - BASE : address - BASE + length])

    def _read_many(self, payload: bytes) -> tuple[int, bytes]:
        out = b""
        for i in range(payload[0]):
            out += self._read(payload[1 + 6 * i : 7 + 6 * i])[1]
        return Status.OK, out

    def _param_info(self, payload: bytes) -> tuple[int, bytes]:
        (pid,) = struct.unpack("<H", payload)
        return (Status.OK, param_info(pid)) if pid < 3 else (Status.UNKNOWN_PARAM, b"")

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
                self.asked[frame.cmd] = self.asked.get(frame.cmd, 0) + 1
                handler = self.handlers.get(frame.cmd)
                status, body = handler(frame.data) if handler else (Status.UNKNOWN_COMMAND, b"")
                reply = encode_frame(frame.cmd | 0x80, self._seq, bytes([frame.seq, status]) + body)
                self._seq = (self._seq + 1) & 0xFF
                with contextlib.suppress(OSError):
                    conn.sendall(reply)

    def close(self) -> None:
        if self._conn is not None:
            with contextlib.suppress(OSError):
                self._conn.shutdown(socket.SHUT_RDWR)
            self._conn.close()
        self._server.close()


@pytest.fixture
def liar() -> Iterator[Callable[..., object]]:
    """``liar(COMMAND=handler, ...)``: a target opened on a peer that lies as told."""
    peers: list[LyingPeer] = []
    targets: list[object] = []

    def make(**overrides: Handler):
        peer = LyingPeer(**overrides)
        peers.append(peer)  # closed even when the handshake fails
        target = open_target(peer.url, timeout=0.5, retries=1)
        target.peer = peer  # type: ignore[attr-defined]
        targets.append(target)
        return target

    yield make
    for target in targets:
        target.close()  # type: ignore[attr-defined]
    for peer in peers:
        peer.close()


def _bad(command: str) -> pytest.RaisesContext:
    return pytest.raises(BadReply, match=rf"^{command}: ")


def test_a_hello_below_the_protocols_smallest_max_payload_is_refused(liar) -> None:
    small = struct.pack("<HH", 1, 64) + HELLO[4:]
    with _bad("HELLO") as caught:
        liar(HELLO=lambda p: (Status.OK, small))
    assert "max_payload 64 is below the protocol's 128" in str(caught.value)


# --- memory ------------------------------------------------------------------------------

def test_the_honest_peer_passes_every_check(liar) -> None:
    target = liar()
    assert target.read_memory(BASE + 4, 20) == bytes(range(4, 24))
    target.write_memory(BASE, b"\x01\x02")
    assert target.read_many([(BASE, 2), (BASE + 10, 3)]) == [b"\x00\x01", b"\x0a\x0b\x0c"]
    assert [r.name for r in target.mem_regions()] == ["data"]
    assert [p.name for p in target.params.list()] == ["p.0", "p.1", "p.2"]
    assert target.params.get(1) == 1
    target.params.save()
    target.log.set_level("info")
    assert target.streams.info().stream_max == 4


def test_a_short_read_mem_reply_is_not_taken_for_values(liar) -> None:
    target = liar(READ_MEM=lambda p: (Status.OK, b"\x01"))
    with _bad("READ_MEM") as caught:
        target.read_memory(BASE, 20)
    assert "1 byte(s) to a read of 20" in str(caught.value)
    assert isinstance(caught.value, ProtocolError)


def test_a_long_read_mem_reply_is_refused(liar) -> None:
    target = liar(READ_MEM=lambda p: (Status.OK, bytes(8)))
    with _bad("READ_MEM"):
        target.read_memory(BASE, 4)


def test_a_write_mem_reply_with_data_is_refused(liar) -> None:
    target = liar(WRITE_MEM=lambda p: (Status.OK, b"\x00\x00"))
    with _bad("WRITE_MEM"):
        target.write_memory(BASE, b"\x05")


def test_a_read_many_reply_of_the_wrong_length_is_refused(liar) -> None:
    target = liar(READ_MANY=lambda p: (Status.OK, b"\x00"))
    with _bad("READ_MANY"):
        target.read_many([(BASE, 2), (BASE + 8, 2)])


def test_a_read_many_refusal_naming_a_range_not_asked_for_is_refused(liar) -> None:
    target = liar(READ_MANY=lambda p: (Status.OUT_OF_RANGE, bytes([9])))
    with _bad("READ_MANY") as caught:
        target.read_many([(BASE, 2), (BASE + 8, 2)])
    assert "range #9 of a request of 2" in str(caught.value)


@pytest.mark.parametrize("body, why", [
    (bytes([1]) + struct.pack("<II", BASE, 16) + bytes([1]) + _text("a") + b"\x00", "left over"),
    (bytes([3]) + struct.pack("<II", BASE, 16) + bytes([1]) + _text("a"), "too short"),
    (bytes([1]) + struct.pack("<II", 0xFFFF_FF00, 0x1000) + bytes([1]) + _text("a"),
     "past the end"),
])
def test_a_mem_regions_table_that_does_not_add_up_is_refused(liar, body, why) -> None:
    target = liar(MEM_REGIONS=lambda p: (Status.OK, body))
    with _bad("MEM_REGIONS") as caught:
        target.mem_regions()
    assert why in str(caught.value)


# --- parameters --------------------------------------------------------------------------

def test_a_param_count_the_table_does_not_have_costs_two_requests(liar) -> None:
    target = liar(PARAM_COUNT=lambda p: (Status.OK, struct.pack("<H", 40_278)))
    with _bad("PARAM_COUNT") as caught:
        target.params.list()
    assert "counts 40278 parameters but has no parameter 40277" in str(caught.value)
    assert target.peer.asked.get(Command.PARAM_INFO, 0) == 1


def test_a_param_info_about_another_parameter_is_refused(liar) -> None:
    target = liar(PARAM_INFO=lambda p: (Status.OK, param_info(0)))
    with _bad("PARAM_INFO") as caught:
        target.params.list()
    assert "asked about 2" in str(caught.value)


@pytest.mark.parametrize("info, why", [
    (lambda pid: param_info(pid, extra=b"\x00\x00"), "left over"),
    (lambda pid: param_info(pid, name="same"), "two parameters are named 'same'"),
    (lambda pid: param_info(pid)[:-2] + bytes([200, 0]), "too short"),  # a unit of 200 bytes
    (lambda pid: struct.pack("<HBB", pid, 6, 0) + bytes(16) + _text("") + bytes(2), "empty name"),
    (lambda pid: struct.pack("<HBB", pid, 6, 0) + bytes(16) + _text("a\nb") + bytes(2),
     "printable ASCII"),
    (lambda pid: struct.pack("<HBB", pid, 42, 0) + bytes(16), "unknown parameter type 42"),
])
def test_malformed_param_info_fields_are_refused(liar, info, why) -> None:
    target = liar(PARAM_INFO=lambda p: (Status.OK, info(struct.unpack("<H", p)[0])))
    with _bad("PARAM_INFO") as caught:
        target.params.list()
    assert why in str(caught.value)


def test_a_param_get_about_another_parameter_is_refused(liar) -> None:
    target = liar(PARAM_GET=lambda p: (Status.OK, struct.pack("<HBi", 0, 6, 1)))
    with _bad("PARAM_GET") as caught:
        target.params.get(2)
    assert "about parameter 0, asked about 2" in str(caught.value)


def test_a_param_get_of_another_type_than_its_info_is_refused(liar) -> None:
    target = liar(PARAM_GET=lambda p: (Status.OK, p[:2] + bytes([7]) + struct.pack("<f", 1)))
    target.params.list()
    with _bad("PARAM_GET") as caught:
        target.params.get(1)
    assert "type f32 here, i32 in its PARAM_INFO" in str(caught.value)


def test_a_param_save_reply_with_data_is_refused(liar) -> None:
    target = liar(PARAM_SAVE=lambda p: (Status.OK, b"\x01"))
    with _bad("PARAM_SAVE"):
        target.params.save()


def test_a_set_log_level_reply_with_data_is_refused(liar) -> None:
    target = liar(SET_LOG_LEVEL=lambda p: (Status.OK, b"\x01"))
    with _bad("SET_LOG_LEVEL"):
        target.log.set_level("info")


# --- streams -----------------------------------------------------------------------------

@pytest.mark.parametrize("body, why", [
    (stream_info(stream_max=9), "9 streams"),
    (stream_info(record_max=MAX_PAYLOAD + 1), "record_max 257"),
    (stream_info(ranges_max=0), "ranges_max 0"),
    (stream_info(states=5), "left over"),
    (stream_info()[:-1] + b"", "too short"),
    (stream_info()[:12] + struct.pack("<BBHBHIII", 7, 0, 1, 1, 0, 0, 0, 0) + stream_info()[41:],
     "unknown state 7"),
])
def test_stream_info_beyond_the_protocol_or_hello_is_refused(liar, body, why) -> None:
    target = liar(STREAM_INFO=lambda p: (Status.OK, body))
    with _bad("STREAM_INFO") as caught:
        target.streams.info()
    assert why in str(caught.value)


@pytest.mark.parametrize("body, why", [
    (struct.pack("<HHIII", 4, MAX_PAYLOAD + 100, 10, 10, 100_000), "more than record_max"),
    (struct.pack("<HHIII", 6, 20, 10, 10, 100_000), "6 bytes per sample, expected 4"),
    (struct.pack("<HHI", 4, 20, 10), "too short"),
])
def test_a_stream_config_reply_that_does_not_fit_is_refused(liar, body, why) -> None:
    target = liar(STREAM_CONFIG=lambda p: (Status.OK, body))
    streamer = target.streams.open()
    try:
        with _bad("STREAM_CONFIG") as caught:
            streamer.configure(0, [(BASE, 4)], batch=1)
        assert why in str(caught.value)
    finally:
        target.unlisten(0xE2, streamer._on_record)


def test_a_stream_start_reply_of_the_wrong_length_is_refused(liar) -> None:
    target = liar(STREAM_START=lambda p: (Status.OK, b"\x01\x02"))
    streamer = target.streams.open()
    try:
        with _bad("STREAM_START"):
            streamer.start([])
    finally:
        target.unlisten(0xE2, streamer._on_record)


# --- the humanoid's motion commands -----------------------------------------------------

@pytest.mark.parametrize("command, call", [
    ("TORQUE", lambda motion: motion.set_torque(True)),
    ("MOTION_SELECT", lambda motion: motion.select(1)),
    ("EMERGENCY_STOP", lambda motion: motion.emergency_stop()),
])
def test_a_motion_reply_of_the_wrong_size_is_refused(liar, command, call) -> None:
    wrong = {"TORQUE": b"", "MOTION_SELECT": b"\x01", "EMERGENCY_STOP": b"\x00"}[command]
    name = command.removeprefix("MOTION_")
    target = liar()  # motion commands are the humanoid's, not in Command: set them by number
    target.peer.handlers[MotionCommand[name].value] = lambda p: (Status.OK, wrong)
    with _bad(command):
        call(motion_for(target))


# --- as the user sees it -----------------------------------------------------------------

def test_the_cli_says_which_command_lied_in_one_line(capsys) -> None:
    peer = LyingPeer(PARAM_COUNT=lambda p: (Status.OK, struct.pack("<H", 40_278)))
    try:
        code = main(["params", peer.url])
    finally:
        peer.close()
    _, err = capsys.readouterr()
    assert code != 0
    assert "PARAM_COUNT" in err and "40278" in err, err
    assert len(err.strip().splitlines()) == 1, err
    assert "Traceback" not in err
    assert peer.asked.get(Command.PARAM_INFO, 0) <= 1
