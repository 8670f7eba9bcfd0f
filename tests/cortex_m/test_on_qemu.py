"""The firmware on the emulated Cortex-M3 over our protocol: handshake, memory, names, params, logs.

Every test boots the cross-built ELF under QEMU (mps2-an385) and talks to it through QEMU's TCP
serial port, the way a user with a real board and a USB-serial cable would.
"""

from __future__ import annotations

import itertools
import math
import struct
import time

import pytest
from wait_support import wait_for, wait_for_progress

from firmware_bridge.codec import encode_frame
from firmware_bridge.errors import LinkError, RemoteError
from firmware_bridge.protocol import Command, LogLevel, LogMessage, Status
from firmware_bridge.qemu import QemuBoard, connect_when_up
from firmware_bridge.schemes import open_target
from workbench.acquire.session import Session

RAM_START, RAM_SIZE = 0x2000_0000, 4 * 1024 * 1024
FLASH_START, FLASH_SIZE = 0x0, 4 * 1024 * 1024


def test_handshake_carries_the_elfs_build_id_and_anchor(target, program) -> None:
    hello = target.hello
    assert hello.byte_order == "little"
    assert hello.address_size == 4
    assert hello.cycle_period_us == 10_000
    assert hello.build_id == program.build_id and len(hello.build_id) == 20
    # Absolutely linked: the anchor's run-time address is its ELF address (load bias 0).
    assert hello.anchor_symbol == "fw_identity"
    assert hello.anchor_address == program.symbols["fw_identity"]


def test_memory_regions_come_from_the_linker_script(target, program) -> None:
    regions = {r.name: r for r in target.mem_regions()}
    assert set(regions) == {"flash", "ram"}
    flash, ram = regions["flash"], regions["ram"]
    assert (flash.start, flash.length, flash.readable, flash.writable) == (
        FLASH_START, FLASH_SIZE, True, False)
    assert (ram.start, ram.length, ram.readable, ram.writable) == (RAM_START, RAM_SIZE, True, True)
    assert program.symbols["__cm_ram_end"] == RAM_START + RAM_SIZE


def test_flash_is_readable_not_writable_and_outside_is_refused(target, program) -> None:
    identity = program.symbols["fw_identity"]
    assert identity < FLASH_SIZE  # const data lives in flash
    assert target.read_memory(identity, 14) == b"humanoid-core\0"
    with pytest.raises(RemoteError) as refused:
        target.write_memory(identity, b"X")
    assert refused.value.status == Status.READ_ONLY
    assert target.read_memory(identity, 1) == b"h"
    with pytest.raises(RemoteError) as outside:
        target.read_memory(RAM_START + RAM_SIZE - 2, 4)  # straddles the end of RAM
    assert outside.value.status == Status.OUT_OF_RANGE
    with pytest.raises(RemoteError):
        target.read_memory(0x4000_4000, 4)  # the UART's registers are not offered


def test_vector_table_in_flash_points_at_the_reset_handler(target, program) -> None:
    initial_sp, reset = struct.unpack("<II", target.read_memory(0, 8))
    assert initial_sp == RAM_START + RAM_SIZE
    assert reset == program.symbols["cm_reset_handler"] | 1  # Thumb bit


def test_image_has_no_global_offset_table(image) -> None:
    """A bare-metal image has no loader: code built position-independent would read its
    globals through a GOT that nothing fills in (and then write through null pointers)."""
    from elftools.elf.elffile import ELFFile

    with open(image.elf, "rb") as handle:
        sections = {section.name: section for section in ELFFile(handle).iter_sections()}
    assert ".got" not in sections or sections[".got"].data_size == 0


def test_read_and_write_by_name(target, program) -> None:
    session = Session(program, target)
    # A struct in flash, read as a tree.
    assert session.read("fw_identity") == {"name": "humanoid-core", "version": "0.1.0"}
    # An element of an array of structs, and an enum member inside it.
    assert session.read("cm_uarts[1].role") in ("CM_UART_ROLE_SERVO_BUS", 2)
    assert session.read("cm_uarts[0].base") == 0x4000_4000
    # A uint16_t array element written and read back, then seen by the other path.
    assert session.write("cm_adc_stub[3]", "777") == 777
    address = program.resolve("cm_adc_stub[3]").address
    assert target.read_memory(address, 2) == (777).to_bytes(2, "little")
    # A double (soft-float, 8-byte aligned by the ARM EABI) in initialised data.
    node = program.resolve("cm_load_alarm_threshold")
    assert node.size == 8 and node.address % 8 == 0
    assert session.read("cm_load_alarm_threshold") == 0.5
    assert session.write("cm_load_alarm_threshold", "0.125") == 0.125
    assert target.read_memory(node.address, 8) == struct.pack("<d", 0.125)


def test_the_firmware_understands_a_double_written_by_name(target, program) -> None:
    session = Session(program, target)
    assert session.read("cm_load_alarms") == 0  # idle cycles are far below half the period
    session.write("cm_load_alarm_threshold", "1e-12")
    wait_for(lambda: session.read("cm_load_alarms") >= 3, "load alarms to count", 20)
    session.write("cm_load_alarm_threshold", "2.5")
    settled = session.read("cm_load_alarms")
    cycles = session.read("sched_stats.cycle_counter")
    wait_for(lambda: session.read("sched_stats.cycle_counter") >= cycles + 3, "more cycles", 20)
    assert session.read("cm_load_alarms") <= settled + 1  # one cycle may have been under way


def test_cycle_load_double_tracks_the_cycle_time(target, program) -> None:
    session = Session(program, target)
    wait_for(lambda: session.read("sched_stats.cycle_counter") > 3, "a few control cycles", 20)
    load = session.read("cm_cycle_load")
    last_ns = session.read("sched_stats.last_cycle_ns")
    assert isinstance(load, float) and not math.isnan(load)
    assert 0.0 < load < 0.05  # an idle cycle is a tiny share of 10 ms
    assert load == pytest.approx(last_ns / 10_000_000, abs=1e-5)


def test_bitfield_masked_write_leaves_its_neighbours(target, program) -> None:
    session = Session(program, target)
    assert session.read("fw_flags.link_up") == 1  # the platform raised it at start
    before = session.read("fw_flags")
    assert session.write("fw_flags.mode", "5") == 5
    assert session.write("fw_flags.estop", "1") == 1
    # The emergency stop drops torque (the motion layer's reaction, in its next cycle);
    # nothing else moved.
    wait_for(lambda: session.read("fw_flags.torque_on") == 0, "torque to drop", 10)
    assert session.read("fw_flags") == {**before, "estop": 1, "mode": 5, "torque_on": 0}
    with pytest.raises(Exception, match="mode"):
        session.write("fw_flags.mode", "8")  # 3 bits: refused before anything is sent
    assert session.read("fw_flags.mode") == 5


def test_parameters(target) -> None:
    names = {p.name for p in target.params.list()}
    assert {"core.log_level", "core.led_blink_ms", "core.cycle_warn_fraction"} <= names
    assert target.params.set("core.led_blink_ms", 250) == 250
    assert target.params.set("core.cycle_warn_fraction", 0.5) == pytest.approx(0.5)
    with pytest.raises(RemoteError) as bad:
        target.params.set("core.led_blink_ms", 1)  # below its minimum of 20
    assert bad.value.status == Status.BAD_VALUE
    with pytest.raises(RemoteError) as read_only:
        target.params.set("core.cycle_period_us", 5000)
    assert read_only.value.status == Status.READ_ONLY
    # The board has no EEPROM: storage is RAM, valid after a save within this run.
    with pytest.raises(RemoteError) as empty:
        target.params.load()
    assert empty.value.status == Status.STORAGE_ERROR
    target.params.save()
    target.params.defaults()
    assert target.params.get("core.led_blink_ms") == 500
    target.params.load()
    assert target.params.get("core.led_blink_ms") == 250


def _logs(received: list, level: LogLevel) -> list[LogMessage]:
    return [m for m in received if isinstance(m, LogMessage) and m.level == level]


def test_logs_at_info_debug_and_warning_and_the_level_filter(messages, program) -> None:
    target, received = messages
    # INFO: sent at start, before the handshake; QEMU's wait=on kept it for us.
    wait_for(lambda: _logs(received, LogLevel.INFO), "the start-up INFO log", 10)
    assert _logs(received, LogLevel.INFO)[0].text == "firmware started, default parameters"
    # DEBUG: a parameter change is logged once the level allows it.
    target.params.set("core.led_blink_ms", 300)
    target.log.set_level("debug")
    target.params.set("core.led_blink_ms", 400)
    debug = wait_for(lambda: _logs(received, LogLevel.DEBUG), "a DEBUG log", 10)
    assert debug[0].text == "param core.led_blink_ms changed"
    # WARNING: the core warns in the cycle after the overrun counter moves.
    session = Session(program, target)
    target.log.set_level("warning")
    session.write("sched_stats.overruns", "3")
    warning = wait_for(lambda: _logs(received, LogLevel.WARNING), "a WARNING log", 20)
    assert warning[0].text == "3 timer overrun(s), 3 in total"
    target.params.set("core.led_blink_ms", 450)  # filtered out at level warning
    target.status.get()
    assert len(_logs(received, LogLevel.DEBUG)) == 1


def test_status_messages_count_cycles_without_gaps(messages) -> None:
    target, received = messages
    assert target.status.set_period(20) == 20  # every second control cycle
    records = wait_for(lambda: [m for m in received if hasattr(m, "cycle_counter")][-6:]
                       if sum(hasattr(m, "cycle_counter") for m in received) >= 8 else None,
                       "eight STATUS messages", 60)
    counters = [r.cycle_counter for r in records]
    steps = {b - a for a, b in itertools.pairwise(counters)}
    assert steps == {2}, counters
    assert target.stats.lost_frames == 0
    assert all(r.overruns == 0 for r in records)
    # uptime follows the cycle counter: SysTick and timer 0 agree on what 10 ms is.
    last = records[-1]
    assert last.uptime_ms == pytest.approx(last.cycle_counter * 10, abs=15)


def test_a_burst_larger_than_the_rx_ring_loses_nothing(target, program) -> None:
    session = Session(program, target)
    before = target.status.get()
    sent_before = target.stats.tx_frames
    unmatched_before = target.stats.unmatched_replies
    count = 2000  # about 18 KB of requests against a 4 KB receive ring
    burst = b"".join(encode_frame(Command.PARAM_COUNT, (200 + i) & 0xFF, b"")
                     for i in range(count))
    target.write_raw(burst)
    # The burst's replies come back first (no request of ours waits for them): await them
    # as long as they keep coming, so the STATUS requests below are not queued behind 2,000
    # replies on a loaded machine (they timed out there, 3 tries of 1 s).
    wait_for_progress(lambda: target.stats.unmatched_replies - unmatched_before, count,
                      "the burst's replies")
    # Every frame the PC sent arrives: the burst plus the framed requests since (the STATUS
    # polls, and any retry of one that timed out while the firmware worked through the burst;
    # a retry may still be on its way when the first attempt's late reply comes back, so the
    # count is awaited rather than taken once).
    def all_arrived():  # type: ignore[no-untyped-def]
        status = target.status.get()
        sent = count + target.stats.tx_frames - sent_before
        return status.rx_frames - before.rx_frames == sent and status

    after = wait_for(all_arrived, "every frame the PC sent to arrive", 60)
    assert after.rx_crc_errors == before.rx_crc_errors
    assert after.rx_bad_frames == before.rx_bad_frames
    # The UART never lost a byte either (QEMU's UART holds the sender back).
    assert session.read("cm_uarts[0].rx_overruns") == 0


def test_qemu_killed_mid_session_is_a_link_error_and_a_new_board_connects(image) -> None:
    board = QemuBoard.start(image.elf)
    try:
        target = connect_when_up(board.url, open_target, timeout=2.0)
        assert target.status.get().rx_frames >= 1
        board.kill()
        with pytest.raises(LinkError, match=r"socket://127\.0\.0\.1"):
            deadline = time.monotonic() + 10
            while time.monotonic() < deadline:
                target.status.get()
        assert not target.alive
        target.close()
    finally:
        board.stop()
    with QemuBoard.start(image.elf) as second, connect_when_up(
            second.url, open_target, timeout=2.0) as again:
        assert again.hello.address_size == 4


def test_a_client_can_leave_and_reconnect_to_the_running_board(board, program) -> None:
    with connect_when_up(board.url, open_target, timeout=2.0) as first:
        Session(program, first).write("cm_adc_stub[0]", "1234")
        cycles = first.status.get().cycle_counter
    with connect_when_up(board.url, open_target, timeout=5.0) as second:
        assert Session(program, second).read("cm_adc_stub[0]") == 1234
        assert second.status.get().cycle_counter >= cycles
