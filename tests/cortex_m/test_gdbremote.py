"""The GDB-remote link: packet codec, a scripted stub over TCP, and QEMU's real gdbstub.

Against QEMU the same variables are read and written through ``gdb://`` and through our own
protocol, and the firmware must keep running between polls (the link halts it only around
each access).
"""

from __future__ import annotations

import socket
import threading
import time

import pytest

from firmware_bridge.errors import LinkError, RemoteError
from firmware_bridge.gdbremote import (
    GdbRemoteTarget,
    RspConnection,
    checksum,
    decode_packet_data,
    escape_binary,
    frame_packet,
    open_gdb_target,
    parse_gdb_url,
)
from firmware_bridge.protocol import Capability, Status
from workbench.acquire.session import Session
from workbench.introspect.program import Program


def test_checksum_and_framing_follow_the_gdb_manual() -> None:
    assert checksum(b"") == b"00"
    assert frame_packet(b"qSupported") == b"$qSupported#37"
    assert frame_packet(b"m0,4") == b"$m0,4#" + b"%02x" % (sum(b"m0,4") % 256)


def test_escapes_and_run_length_decoding() -> None:
    assert escape_binary(b"a$#}*b") == b"a}\x04}\x03}]}\nb"
    assert decode_packet_data(escape_binary(bytes(range(256)))) == bytes(range(256))
    assert decode_packet_data(b"0* ") == b"0000"  # ' ' is 32: three more repeats
    with pytest.raises(Exception, match="run-length"):
        decode_packet_data(b"*!")


def test_urls_are_checked() -> None:
    assert parse_gdb_url("gdb://127.0.0.1:3333") == ("127.0.0.1", 3333, True)
    assert parse_gdb_url("gdb://probe:2331?halt=0") == ("probe", 2331, False)
    for bad in ("gdb://nohost", "socket://a:1", "gdb://a:1?halt=maybe", "gdb://a:1?x=1"):
        with pytest.raises(LinkError):
            parse_gdb_url(bad)


class ScriptedStub:
    """A GDB server on a real socket that answers from a dict and corrupts chosen replies."""

    def __init__(self, replies: dict[bytes, bytes], corrupt_first: set[bytes]) -> None:
        self.replies = replies
        self.corrupt_first = set(corrupt_first)
        self.received: list[bytes] = []
        self.nacks = 0
        self.server = socket.create_server(("127.0.0.1", 0))
        self.port = self.server.getsockname()[1]
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        conn, _ = self.server.accept()
        buffer = b""
        with conn:
            while True:
                data = conn.recv(4096)
                if not data:
                    return
                buffer += data
                while True:
                    if buffer[:1] in (b"+", b"-"):
                        if buffer[:1] == b"-":
                            self.nacks += 1
                            conn.sendall(self.last)
                        buffer = buffer[1:]
                        continue
                    end = buffer.find(b"#")
                    if not buffer.startswith(b"$") or end < 0 or len(buffer) < end + 3:
                        break
                    payload = buffer[1:end]
                    buffer = buffer[end + 3 :]
                    self.received.append(payload)
                    reply = self.replies.get(payload, b"")
                    self.last = frame_packet(reply)
                    wire = self.last
                    if payload in self.corrupt_first:
                        self.corrupt_first.discard(payload)
                        wire = wire[:-2] + (b"00" if wire[-2:] != b"00" else b"11")
                    conn.sendall(b"+" + wire)


def test_a_corrupted_reply_is_refused_and_resent() -> None:
    stub = ScriptedStub(
        {b"qSupported:swbreak+;hwbreak+": b"PacketSize=100", b"?": b"S05",
         b"m20000000,4": b"78563412", b"m20000004,2": b"E14"},
        corrupt_first={b"m20000000,4"},
    )
    conn = RspConnection.connect("127.0.0.1", stub.port, timeout=2.0)
    target = GdbRemoteTarget(conn, halt=False)
    assert target.packet_size == 0x100
    assert target.capabilities & Capability.MEMORY and not target.capabilities & Capability.LOG
    assert target.read_memory(0x2000_0000, 4) == bytes.fromhex("78563412")
    assert stub.nacks == 1 and conn.checksum_errors == 1
    with pytest.raises(RemoteError) as refused:
        target.read_memory(0x2000_0004, 2)
    assert refused.value.status == Status.OUT_OF_RANGE
    assert not any(p.startswith(b"c") for p in stub.received)  # halt=0: never resumed
    target.close()
    stub.thread.join(5)
    stub.server.close()
    assert stub.received[-1] == b"D"  # detached


def test_a_dead_stub_is_a_link_error() -> None:
    with socket.create_server(("127.0.0.1", 0)) as server:
        port = server.getsockname()[1]
        result: list[BaseException] = []

        def client() -> None:
            try:
                RspConnection.connect("127.0.0.1", port, timeout=2.0).transact(b"?")
            except BaseException as exc:  # recorded for the assertion below
                result.append(exc)

        thread = threading.Thread(target=client)
        thread.start()
        conn, _ = server.accept()
        conn.close()
        thread.join(5)
    assert isinstance(result[0], LinkError) and "link lost" in str(result[0])


# --- against QEMU's gdbstub -------------------------------------------------------------------


@pytest.fixture
def gdb_target(board, target, image):
    # QEMU opens the gdbstub only once the PC UART has its client (the target fixture).
    with open_gdb_target(board.gdb_url, elf=image.elf) as stub:
        yield stub


def test_gdb_link_reads_what_the_protocol_reads(gdb_target, target, program) -> None:
    over_gdb = Session(program, gdb_target)
    over_protocol = Session(program, target)
    assert gdb_target.byte_order == "little" and gdb_target.address_size == 4
    assert gdb_target.packet_size == 0x1000  # QEMU 7.2 announces PacketSize=1000
    assert over_gdb.read("fw_identity") == over_protocol.read("fw_identity")
    assert over_gdb.read("cm_uarts[1].role") == over_protocol.read("cm_uarts[1].role")
    assert over_gdb.read("cm_load_alarm_threshold") == 0.5
    # A long read is split to fit the packet size.
    assert gdb_target.read_memory(0, 5000) == target.read_memory(0, 5000)


def test_gdb_link_writes_what_the_protocol_then_reads(gdb_target, target, program) -> None:
    over_gdb = Session(program, gdb_target)
    over_protocol = Session(program, target)
    assert over_gdb.write("cm_adc_stub[5]", "4321") == 4321
    assert over_protocol.read("cm_adc_stub[5]") == 4321
    assert over_gdb.write("cm_load_alarm_threshold", "0.75") == 0.75
    assert over_protocol.read("cm_load_alarm_threshold") == 0.75
    before = over_protocol.read("fw_flags")
    assert over_gdb.write("fw_flags.mode", "6") == 6  # a bitfield by masked write
    assert over_protocol.read("fw_flags") == {**before, "mode": 6}  # its neighbours kept
    many = gdb_target.read_many([(program.resolve("cm_adc_stub[5]").address, 2), (0, 4)])
    assert many[0] == (4321).to_bytes(2, "little") and len(many[1]) == 4


def test_firmware_keeps_running_between_gdb_polls(gdb_target, target, program) -> None:
    over_gdb = Session(program, gdb_target)
    first = over_gdb.read("sched_stats.cycle_counter")
    deadline = time.monotonic() + 20
    while over_gdb.read("sched_stats.cycle_counter") < first + 3:
        assert time.monotonic() < deadline, "the firmware did not run on between polls"
        time.sleep(0.05)
    # The protocol link still answers while the gdb link is attached (the guest is running).
    assert target.status.get().cycle_counter >= first + 3


def test_gdb_refuses_unmapped_memory_clearly(gdb_target) -> None:
    with pytest.raises(RemoteError, match="refused by the stub") as refused:
        gdb_target.read_memory(0xF000_0000, 4)
    assert refused.value.status == Status.OUT_OF_RANGE
    assert gdb_target.read_memory(0, 4)  # and the link is still usable


def test_qemu_killed_under_the_gdb_link_is_a_link_error(board, target, image) -> None:
    stub = open_gdb_target(board.gdb_url, elf=image.elf)
    board.kill()
    with pytest.raises(LinkError, match="gdb://"):
        stub.read_memory(0, 4)
    stub.close()


def test_read_and_write_commands_over_gdb_url(board, target, image, capsys) -> None:
    """``workbench read/write gdb://…`` as a user types them, with the ELF for the layout."""
    from workbench.cli import main

    url = board.gdb_url
    assert main(["write", url, "cm_adc_stub[2]=777", "--elf", str(image.elf)]) == 0
    capsys.readouterr()
    assert main(["read", url, "cm_adc_stub[2]", "--elf", str(image.elf), "--json"]) == 0
    assert "777" in capsys.readouterr().out
    assert Session(Program.load(image.elf), target).read("cm_adc_stub[2]") == 777
