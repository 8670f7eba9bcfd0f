"""The real firmware end to end, through sim://, a TCP socket and a pty (see conftest.py).

Addresses come from the ELF's symbol table (pyelftools) plus the load bias
``anchor_address - st_value(anchor_symbol)``; values are cross-checked against what the
firmware itself reports (STATUS, parameters) wherever it can see them.
"""

from __future__ import annotations

import itertools
import signal
import struct
import threading
import time

import pytest
from elf_facts import bitfield, gnu_build_id, symbol
from load_support import Interval, ThreadClock, thread_named

from firmware_bridge.api import MemoryTarget
from firmware_bridge.codec import encode_frame
from firmware_bridge.errors import LinkError, RemoteError, RequestTimeout
from firmware_bridge.protocol import Command, LogLevel, LogMessage, Status, StatusRecord
from firmware_bridge.schemes import open_target
from firmware_bridge.target import Target

pytestmark = pytest.mark.timeout(60)


def bias(target: Target, elf) -> int:
    return target.hello.anchor_address - symbol(elf, target.hello.anchor_symbol)[0]


def address_of(target: Target, elf, name: str) -> int:
    return symbol(elf, name)[0] + bias(target, elf)


def wait_for(predicate, timeout: float = 5.0, what: str = "condition"):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.01)
    raise AssertionError(f"timed out waiting for {what}")


def test_handshake_matches_the_elf(link) -> None:
    with open_target(link.url) as target:
        assert isinstance(target, MemoryTarget)
        hello = target.hello
        assert hello.protocol_version == 1
        assert hello.build_id == gnu_build_id(link.elf)
        assert hello.firmware_name == "humanoid-core"
        assert hello.anchor_symbol == "fw_identity"
        assert hello.cycle_period_us == 10_000
        assert hello.max_payload >= 128
        identity = target.read_memory(hello.anchor_address, symbol(link.elf, "fw_identity")[1])
        assert identity.startswith(b"humanoid-core\0")
        if link.kind == "sim":
            assert target.elf_path == link.elf
            assert target.map_path is not None and target.map_path.is_file()
        else:
            assert target.elf_path is None and target.map_path is None


def test_read_and_write_a_variable(link) -> None:
    with open_target(link.url) as target:
        address = address_of(target, link.elf, "fw_active_module")
        assert symbol(link.elf, "fw_active_module")[1] == 4
        value = 0x1234ABCD
        target.write_memory(address, value.to_bytes(4, target.byte_order))
        assert target.read_memory(address, 4) == value.to_bytes(4, target.byte_order)
        assert target.status.get().active_module == value  # the firmware sees our write
        target.write_memory(address, bytes(4))
        assert target.status.get().active_module == 0


def test_masked_write_changes_only_the_bitfield(link) -> None:
    with open_target(link.url) as target:
        base = address_of(target, link.elf, "fw_flags")
        byte, bit, size = bitfield(link.elf, "fw_flags.mode")
        t_byte, t_bit, _ = bitfield(link.elf, "fw_flags.torque_on")
        assert (size, t_byte) == (3, byte)
        address = base + byte
        mask = ((1 << size) - 1) << bit
        # The firmware itself flips neighbours in this byte while it starts (torque on at the
        # first servo output, the gyro calibration flag for its first cycles): wait until it
        # has settled, so that any other change would be the masked write's fault.
        c_byte, c_bit, _ = bitfield(link.elf, "fw_flags.calibrating")
        assert c_byte == byte
        wait_for(lambda: not target.read_memory(address, 1)[0] & (1 << c_bit)
                 and target.status.get().cycle_counter > 2, what="the firmware's start-up")
        (before,) = target.read_memory(address, 1)
        after = target.masked_write(address, bytes([(5 << bit) & mask]), bytes([mask]))
        assert after[0] == (before & ~mask) | (5 << bit)
        assert target.read_memory(address, 1) == after
        # set torque_on: mode keeps its value
        torque = 1 << t_bit
        after2 = target.masked_write(address, bytes([torque]), bytes([torque]))
        assert after2[0] == after[0] | torque
        assert (after2[0] & mask) >> bit == 5


def test_read_many_agrees_with_single_reads(link) -> None:
    with open_target(link.url) as target:
        # Variables the running firmware does not change by itself (the LED and the flags
        # do: a read-many and the single reads after it would see different moments).
        names = ["fw_identity", "fw_led_blink_ms", "log_level", "fw_cycle_warn_fraction"]
        ranges = [(address_of(target, link.elf, n), symbol(link.elf, n)[1]) for n in names]
        assert target.read_many(ranges) == [target.read_memory(a, n) for a, n in ranges]
        # more ranges than one request can hold: split into several READ_MANY frames
        anchor = target.hello.anchor_address
        identity = target.read_memory(anchor, 16)
        many = [(anchor + i % 16, 1) for i in range(600)]
        frames_before = target.stats.tx_frames
        assert b"".join(target.read_many(many)) == bytes(identity[i % 16] for i in range(600))
        assert 2 <= target.stats.tx_frames - frames_before <= 10


def test_out_of_range_addresses_are_refused(link) -> None:
    with open_target(link.url) as target:
        regions = target.mem_regions()
        assert any(r.writable for r in regions) and any(not r.writable for r in regions)
        beyond = max(r.end for r in regions) + 0x10000
        with pytest.raises(RemoteError) as info:
            target.read_memory(beyond, 4)
        assert info.value.status == Status.OUT_OF_RANGE
        data = next(r for r in regions if r.writable)
        with pytest.raises(RemoteError) as info:
            target.read_memory(data.end - 2, 4)  # straddles the end of the region
        assert info.value.status == Status.OUT_OF_RANGE
        anchor = target.hello.anchor_address
        with pytest.raises(RemoteError) as info:
            target.write_memory(anchor, b"X")  # const data: a readable, read-only region
        assert info.value.status == Status.READ_ONLY
        assert target.read_memory(anchor, 1) == b"h"
        good = (anchor, 4)
        with pytest.raises(RemoteError, match="range #2") as info:
            target.read_many([good, good, (beyond, 4), good])
        assert info.value.status == Status.OUT_OF_RANGE
        assert target.read_memory(anchor, 4) == b"huma"  # still in sync


@pytest.mark.parametrize("cmd", [0x2F, 0x5F, 0x99])
def test_unknown_commands_get_an_error_reply(link, cmd: int) -> None:
    with open_target(link.url) as target:
        with pytest.raises(RemoteError) as info:
            target.request(cmd)
        assert info.value.status == Status.UNKNOWN_COMMAND
        assert target.status.get().rx_frames >= 2  # and the link carries on


def test_parameters_set_save_and_survive_a_restart(link) -> None:
    name = "core.led_blink_ms"
    with open_target(link.url) as target:
        info = target.params.info(name)
        assert info.persistent and info.default == 500
        assert target.params.set(name, 1234) == 1234
        assert target.params.get(name) == 1234
        # the parameter is the firmware's variable
        address = address_of(target, link.elf, "fw_led_blink_ms")
        assert target.read_memory(address, 2) == (1234).to_bytes(2, target.byte_order)
        with pytest.raises(RemoteError) as refused:
            target.params.set(name, info.minimum - 1)
        assert refused.value.status == Status.BAD_VALUE
        with pytest.raises(RemoteError) as refused:
            target.params.set("core.cycle_period_us", 10_000)
        assert refused.value.status == Status.READ_ONLY
        with pytest.raises(RemoteError) as refused:
            target.params.get(target.params.count())
        assert refused.value.status == Status.UNKNOWN_PARAM
        assert target.params.get(name) == 1234  # the refusals changed nothing
        target.params.save()
    url = link.restart()
    with open_target(url) as target:
        assert target.params.get(name) == 1234
        target.params.defaults()
        assert target.params.get(name) == 500
        target.params.load()
        assert target.params.get(name) == 1234


def test_log_level_filter(link) -> None:
    with open_target(link.url) as target, target.log.subscribe() as sub:
        name = "core.led_blink_ms"
        target.log.set_level(LogLevel.DEBUG)
        target.params.set(name, 600)
        target.log.set_level(LogLevel.INFO)
        target.params.set(name, 700)  # a debug message now: filtered out by the firmware
        target.log.set_level("debug")
        target.params.set(name, 800)
        target.status.get()  # one more round trip: every earlier message has arrived
        messages = []
        while (item := sub.get(timeout=0)) is not None:
            messages.append(item)
        assert messages and all(isinstance(m, LogMessage) for m in messages)  # no STATUS
        changed = [m for m in messages if name in m.text]
        assert len(changed) == 2
        assert all(m.level == LogLevel.DEBUG for m in changed)
        assert changed[0].cycle <= changed[1].cycle
        with pytest.raises(RemoteError) as info:
            target.request(Command.SET_LOG_LEVEL, bytes([5]))
        assert info.value.status == Status.BAD_VALUE


def test_status_messages_follow_the_period(link) -> None:
    with open_target(link.url) as target, target.status.subscribe() as sub:
        assert target.status.set_period(45) == 50  # rounded up to whole 10 ms cycles
        records = []
        deadline = time.monotonic() + 5
        while len(records) < 6 and time.monotonic() < deadline:
            item = sub.get(timeout=0.5)
            if item is not None:
                records.append(item)
        assert len(records) == 6 and all(isinstance(r, StatusRecord) for r in records)
        last = target.status.last  # the engine keeps the last record it saw
        assert last is not None and last.cycle_counter >= records[-1].cycle_counter
        # the first record may still be due to the old period
        steps = [b.cycle_counter - a.cycle_counter for a, b in itertools.pairwise(records[1:])]
        assert all(step == 5 for step in steps), steps
        assert target.status.set_period(0) == 0
        target.status.get()
        while sub.get(timeout=0) is not None:
            pass
        assert sub.get(timeout=0.3) is None  # stopped: nothing in 30 cycles


def test_warning_log_on_timer_overruns(posix_firmware) -> None:
    """Stopping the POSIX firmware makes its timer overrun on resume: a warning, if let through."""
    firmware = posix_firmware("tcp")
    with open_target(firmware.url) as target, target.subscribe(status=False) as sub:

        def stall() -> int:
            before = target.status.get().overruns
            firmware.process.send_signal(signal.SIGSTOP)
            time.sleep(0.05)  # the stall itself, not a wait for a result
            firmware.process.send_signal(signal.SIGCONT)
            return wait_for(lambda: target.status.get().overruns > before, what="overruns")

        target.log.set_level(LogLevel.ERROR)
        stall()
        target.status.get()
        assert not [m for m in iter(lambda: sub.get(timeout=0), None) if isinstance(m, LogMessage)]
        target.log.set_level(LogLevel.WARNING)
        stall()
        message = wait_for(lambda: sub.get(timeout=0.05), what="the overrun warning")
        assert message.level == LogLevel.WARNING and "overrun" in message.text


def test_a_new_session_on_a_pty_is_not_counted_as_lost_frames(posix_firmware) -> None:
    """Over a serial line nothing tells the firmware that the PC restarted: HELLO does."""
    firmware = posix_firmware("pty")
    with open_target(firmware.url) as target:
        # Past SEQ 128: a restart at 0 would look like a gap of fewer than 128 frames.
        for _ in range(200):
            target.status.get()
    with open_target(firmware.url) as target:  # SEQ starts at 0 again
        assert target.status.get().rx_lost_frames == 0


def test_error_log_and_reply_when_storage_fails(posix_firmware, tmp_path) -> None:
    """A parameter file that cannot be written (here: a path under a regular file)."""
    blocker = tmp_path / "not-a-directory"
    blocker.write_text("a file where the firmware expects a directory")
    firmware = posix_firmware("tcp", storage=blocker / "params.bin")
    with open_target(firmware.url) as target, target.subscribe(status=False) as sub:
        with pytest.raises(RemoteError) as info:
            target.params.save()
        assert info.value.status == Status.STORAGE_ERROR
        message = wait_for(lambda: sub.get(timeout=0.05), what="the error message")
        assert message.level == LogLevel.ERROR and "save failed" in message.text
        target.log.set_level(LogLevel.OFF)  # nothing at all now, not even errors
        with pytest.raises(RemoteError):
            target.params.save()
        target.status.get()
        assert sub.get(timeout=0.2) is None


def test_info_log_at_start_of_the_simulated_robot(tmp_path) -> None:
    from bridge_support import sim_url

    seen: list[LogMessage] = []
    url = sim_url(tmp_path / "params.bin")
    with open_target(url, on_message=seen.append) as target:
        target.status.get()
        wait_for(lambda: any(isinstance(m, LogMessage) for m in seen), what="start message")
        start = next(m for m in seen if isinstance(m, LogMessage))
        assert start.level == LogLevel.INFO and "default parameters" in start.text
        target.params.save()
    seen.clear()
    with open_target(url, on_message=seen.append):
        wait_for(lambda: any(isinstance(m, LogMessage) for m in seen), what="start message")
        assert "loaded from storage" in next(m for m in seen if isinstance(m, LogMessage)).text


def _corrupted_frames(target: Target) -> bytes:
    request = encode_frame(Command.READ_MEM, 0, struct.pack("<QH", target.hello.anchor_address, 4))
    flipped = bytearray(request)
    flipped[8] ^= 0x10  # inside the address: CRC error
    bad_escape = request[:3] + b"\x7d\x41" + request[3:]
    truncated = request[:-3]
    return b"garbage\x00\xff" + bytes(flipped) + bad_escape + truncated


def test_corrupted_frames_are_counted_and_sync_is_kept(link) -> None:
    with open_target(link.url, timeout=2.0) as target:
        before = target.status.get()
        target.write_raw(_corrupted_frames(target))
        assert target.read_memory(target.hello.anchor_address, 4) == b"huma"
        after = target.status.get()
        assert after.rx_crc_errors == before.rx_crc_errors + 1
        assert after.rx_bad_frames == before.rx_bad_frames + 2
        assert after.rx_lost_frames == before.rx_lost_frames
        wait_for(lambda: target.stats.frame_errors >= 1, what="FRAME_ERROR report")


def test_many_requests_in_flight_from_several_threads(link) -> None:
    with open_target(link.url) as target:
        anchor = target.hello.anchor_address
        identity = target.read_memory(anchor, 16)
        errors: list[BaseException] = []

        def work(offset: int) -> None:
            try:
                for _ in range(40):
                    assert target.read_memory(anchor + offset, 4) == identity[offset : offset + 4]
            except BaseException as exc:
                errors.append(exc)

        threads = [threading.Thread(target=work, args=(i,)) for i in range(8)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(30)
        assert not errors
        stats = target.stats
        assert stats.lost_frames == 0 and stats.crc_errors == 0 and stats.timeouts == 0


@pytest.mark.parametrize("mode", ["tcp", "pty"])
def test_killed_firmware_is_a_link_error_not_a_hang(posix_firmware, mode: str) -> None:
    firmware = posix_firmware(mode)
    with open_target(firmware.url, timeout=5.0) as target:
        target.status.get()
        firmware.kill()
        started = time.monotonic()
        with pytest.raises(LinkError) as info:
            for _ in range(100):
                target.status.get()
        assert not isinstance(info.value, RequestTimeout)
        assert time.monotonic() - started < 3.0
        assert not target.alive


def _cycles_over(target: Target, seconds: float) -> tuple[int, Interval]:
    """Cycles the simulated firmware ran in about ``seconds``, and what its thread got."""
    clock = ThreadClock(thread_named("fwsim-runner")).start()
    first = target.status.get().cycle_counter
    time.sleep(seconds)  # the measurement interval
    second = target.status.get().cycle_counter
    return second - first, clock.stop()


def test_sim_runs_in_real_time_or_as_fast_as_possible(tmp_path) -> None:
    from bridge_support import sim_url

    # Rates are stated per second the simulation's thread was given, not per wall second,
    # so a CPU-bound job beside the test (which keeps that thread waiting) changes nothing.
    with open_target(sim_url(tmp_path / "p.bin")) as target:
        cycles, got = _cycles_over(target, 1.0)
        # Real time: never ahead of the wall clock, and behind it by no more than the time the
        # thread was kept waiting for a CPU (100 cycles a second; the reads' round trips and
        # one cycle of phase make the 15 %).
        assert cycles <= 115 * got.wall_s, (cycles, got)
        assert cycles >= 85 * got.allowed_s, (cycles, got)
    # As fast as possible: it never paces itself, and per second it ran, with the MuJoCo body
    # several times real time, without it (the firmware alone) more than ten times. Paced, the
    # thread would want a CPU a few per cent of the time (one cycle's work every 10 ms); the
    # time it waits for the GIL the test's own reads hold is neither run nor run-queue wait,
    # so "busy" is below 1 even when it never sleeps (0.88 seen in a clean-clone run).
    for options, least in (({"realtime": "0"}, 300), ({"realtime": "0", "body": "0"}, 1000)):
        with open_target(sim_url(tmp_path / "p.bin", **options)) as target:
            cycles, got = _cycles_over(target, 0.5)
            assert got.busy > 0.5, (options, got)
            assert cycles / got.run_s > least, (options, cycles, got)


def test_only_one_sim_link_per_process(tmp_path) -> None:
    from bridge_support import sim_url

    with open_target(sim_url(tmp_path / "p.bin")), pytest.raises(LinkError, match="already open"):
        open_target(sim_url(tmp_path / "q.bin"))
    with open_target(sim_url(tmp_path / "p.bin")) as target:  # free again after close
        assert target.status.get().cycle_counter >= 0


def test_sim_url_options_are_checked(tmp_path) -> None:
    for url, match in [
        ("sim://?bogus=1", "unknown option"),
        ("sim://?speed=-1", "speed"),
        ("sim://?realtime=maybe", "boolean"),
        ("sim://elsewhere", "unexpected"),
    ]:
        with pytest.raises(LinkError, match=match):
            open_target(url)
