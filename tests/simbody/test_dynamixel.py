"""The emulated RX servos and their timed bus: packets, error bits, status levels, timing."""

from __future__ import annotations

import pytest

from firmware_bridge.simbody import dynamixel as dxl


def make_bus(*ids: int, level: int = 2, delay: int = 0) -> dxl.DynamixelBus:
    return dxl.DynamixelBus([dxl.ServoEmulator(i, "RX-28", return_delay=delay,
                                               status_return_level=level) for i in ids])


def test_checksum_examples_from_the_manual() -> None:
    assert dxl.checksum(bytes.fromhex("01 02 01")) == 0xFB
    assert dxl.checksum(bytes.fromhex("01 04 02 2B 01")) == 0xCC
    # REFERENCE.md's WRITE example (-> AA) contradicts the formula: 0x79 inverted is 0x86.
    assert dxl.checksum(bytes.fromhex("01 05 03 0C 64")) == 0x86
    assert dxl.build_packet(1, dxl.PING) == bytes.fromhex("FF FF 01 02 01 FB")
    assert dxl.build_packet(1, dxl.READ, bytes([0x2B, 1])) == bytes.fromhex(
        "FF FF 01 04 02 2B 01 CC")


def test_ping_answers_with_an_empty_status() -> None:
    bus = make_bus(1)
    (reply,) = bus.transmit(dxl.build_packet(1, dxl.PING), 100.0)
    assert reply.data == bytes.fromhex("FF FF 01 02 00 FC")
    assert reply.servo_id == 1


def test_read_returns_the_table_and_present_state() -> None:
    bus = make_bus(3)
    servo = bus.servo(3)
    servo.sample_state = lambda s: dxl.PresentState(700, 0x400 | 12, 55)
    (reply,) = bus.transmit(dxl.build_packet(3, dxl.READ, bytes([dxl.MODEL_NUMBER, 4])), 0.0)
    status = dxl.parse_status(reply.data)
    assert status.error == 0
    assert status.params == bytes([28, 0, 0x1B, 3])
    (reply,) = bus.transmit(dxl.build_packet(3, dxl.READ, bytes([dxl.PRESENT_POSITION, 6])), 0.0)
    params = dxl.parse_status(reply.data).params
    assert int.from_bytes(params[0:2], "little") == 700
    assert int.from_bytes(params[2:4], "little") == 0x400 | 12
    assert int.from_bytes(params[4:6], "little") == 55


def test_write_changes_the_table_and_notifies_the_actuator() -> None:
    bus = make_bus(1)
    commanded: list[int] = []
    servo = bus.servo(1)
    servo.on_command = lambda s: commanded.append(s.goal_position)
    (reply,) = bus.transmit(dxl.build_packet(1, dxl.WRITE, bytes([dxl.GOAL_POSITION, 0x00, 0x03])),
                            0.0)
    assert dxl.parse_status(reply.data).error == 0
    assert servo.goal_position == 0x300
    assert commanded == [0x300]


@pytest.mark.parametrize(("level", "answered"), [
    (0, {dxl.PING}), (1, {dxl.PING, dxl.READ}), (2, {dxl.PING, dxl.READ, dxl.WRITE})])
def test_status_return_level(level: int, answered: set[int]) -> None:
    bus = make_bus(1, level=level)
    packets = {
        dxl.PING: dxl.build_packet(1, dxl.PING),
        dxl.READ: dxl.build_packet(1, dxl.READ, bytes([dxl.ID, 1])),
        dxl.WRITE: dxl.build_packet(1, dxl.WRITE, bytes([dxl.LED, 1])),
    }
    got = {instr for instr, pkt in packets.items() if bus.transmit(pkt, 0.0)}
    assert got == answered
    assert bus.servo(1).table[dxl.LED] == 1  # the unanswered write still happened


def test_broadcast_is_applied_and_never_answered() -> None:
    bus = make_bus(1, 2)
    assert bus.transmit(dxl.build_packet(dxl.BROADCAST_ID, dxl.WRITE, bytes([dxl.LED, 1])),
                        0.0) == []
    assert all(s.table[dxl.LED] == 1 for s in bus.servos)


def test_bad_checksum_is_ignored() -> None:
    bus = make_bus(1)
    packet = bytearray(dxl.build_packet(1, dxl.WRITE, bytes([dxl.GOAL_POSITION, 0x10, 0x01])))
    packet[-1] ^= 0x01
    assert bus.transmit(bytes(packet), 0.0) == []
    servo = bus.servo(1)
    assert servo.goal_position == 512
    assert servo.stats.bad_checksum == 1
    # The bus is still in step: the next good packet is handled.
    assert bus.transmit(dxl.build_packet(1, dxl.PING), 0.0)


def test_sync_write_sets_each_servo_its_block() -> None:
    bus = make_bus(1, 2, 3)
    packet = dxl.sync_write(dxl.GOAL_POSITION, {1: b"\x00\x01", 3: b"\x20\x03"})
    # LEN = (L + 1) * n + 4
    assert packet[3] == (2 + 1) * 2 + 4
    assert bus.transmit(packet, 0.0) == []
    assert [s.goal_position for s in bus.servos] == [0x100, 512, 0x320]


def test_reg_write_waits_for_action() -> None:
    bus = make_bus(1, 2)
    for i in (1, 2):
        bus.transmit(dxl.build_packet(i, dxl.REG_WRITE, bytes([dxl.GOAL_POSITION, 0, 2])), 0.0)
    assert [s.goal_position for s in bus.servos] == [512, 512]
    assert all(s.table[dxl.REGISTERED] == 1 for s in bus.servos)
    bus.transmit(dxl.build_packet(dxl.BROADCAST_ID, dxl.ACTION), 0.0)
    assert [s.goal_position for s in bus.servos] == [0x200, 0x200]
    assert all(s.table[dxl.REGISTERED] == 0 for s in bus.servos)


@pytest.mark.parametrize(("params", "instruction", "error"), [
    (bytes([dxl.PRESENT_POSITION, 0, 0]), dxl.WRITE, dxl.ERR_RANGE),  # read-only
    (bytes([48, 4]), dxl.READ, dxl.ERR_RANGE),  # past the table
    (bytes([dxl.MOVING_SPEED, 0xFF, 0x07]), dxl.WRITE, dxl.ERR_RANGE),  # value > 1023
    (b"", 0x33, dxl.ERR_INSTRUCTION),
])
def test_error_bits(params: bytes, instruction: int, error: int) -> None:
    bus = make_bus(1)
    before = bytes(bus.servo(1).table)
    (reply,) = bus.transmit(dxl.build_packet(1, instruction, params), 0.0)
    assert dxl.parse_status(reply.data).error == error
    assert bytes(bus.servo(1).table) == before


def test_goal_outside_angle_limits_is_clamped_and_flagged() -> None:
    bus = make_bus(1)
    bus.transmit(dxl.build_packet(1, dxl.WRITE, bytes([dxl.CW_ANGLE_LIMIT, 100, 0, 0, 3])), 0.0)
    (reply,) = bus.transmit(dxl.build_packet(1, dxl.WRITE, bytes([dxl.GOAL_POSITION, 50, 0])),
                            0.0)
    assert dxl.parse_status(reply.data).error == dxl.ERR_ANGLE
    assert bus.servo(1).goal_position == 100


def test_overload_bit_when_load_reaches_torque_limit() -> None:
    bus = make_bus(1)
    servo = bus.servo(1)
    servo.sample_state = lambda s: dxl.PresentState(512, 0, 0x400 | 1023)
    servo.write_params(bytes([dxl.TORQUE_ENABLE, 1]))
    (reply,) = bus.transmit(dxl.build_packet(1, dxl.PING), 0.0)
    assert dxl.parse_status(reply.data).error == dxl.ERR_OVERLOAD


def test_reply_timing_follows_bytes_and_return_delay() -> None:
    bus = make_bus(1, delay=50)  # 100 us
    query = dxl.build_packet(1, dxl.READ, bytes([dxl.PRESENT_POSITION, 2]))
    (reply,) = bus.transmit(query, 1000.0)
    assert bus.byte_time_us == 10.0
    assert reply.start_us == pytest.approx(1000.0 + bus.processing_us + 100.0)
    assert reply.end_us - reply.start_us == pytest.approx(len(reply.data) * 10.0)


def test_packet_split_across_calls_and_garbage_before_it() -> None:
    bus = make_bus(1)
    packet = dxl.build_packet(1, dxl.PING)
    assert bus.transmit(b"\x00\x13" + packet[:3], 50.0) == []
    (reply,) = bus.transmit(packet[3:], 80.0)
    assert reply.start_us == pytest.approx(80.0 + bus.processing_us)
    assert bus.stats.garbage_bytes == 2


def test_replies_of_two_packets_in_one_write_do_not_overlap() -> None:
    bus = make_bus(1, 2, delay=0)
    data = dxl.build_packet(1, dxl.PING) + dxl.build_packet(2, dxl.PING)
    first, second = bus.transmit(data, 120.0)
    # Servo 1 would be due at 64 us but the master holds the line until 120 us.
    assert first.start_us == pytest.approx(120.0)
    assert second.start_us == pytest.approx(first.end_us)


def test_status_queries_per_cycle() -> None:
    """How many present-state READs fit a 10 ms cycle after a 10-servo SYNC_WRITE."""
    from firmware_bridge.simbody.bench import run_bus_cycle

    results = {}
    for delay in (0, 10, 50, 250):
        bus = make_bus(*range(1, 11), level=1, delay=delay)
        sync = dxl.sync_write(dxl.GOAL_POSITION, {i: b"\x00\x02" for i in range(1, 11)})
        result = run_bus_cycle(bus, [sync], list(range(1, 11)), 0.0)
        per_query = 200.0 + bus.processing_us + 2 * delay
        expected = int((10_000 - len(sync) * 10) // per_query)
        assert result.queries_answered == result.queries_sent
        assert abs(result.queries_answered - expected) <= 1
        results[2 * delay] = result.queries_answered
    print("status queries per 10 ms per bus by return delay (us):", results)


def _goal_sync_write(goals: dict[int, int]) -> bytes:
    return dxl.sync_write(dxl.GOAL_POSITION, {i: bytes([g & 0xFF, g >> 8])
                                              for i, g in goals.items()})


def test_whole_packets_and_byte_by_byte_delivery_do_the_same() -> None:
    """A master hands over whole packets (the fast path); split delivery takes the general
    path. Servo tables, replies and their timing must not depend on which one ran."""
    packets = [
        _goal_sync_write({1: 100, 2: 900, 3: 1023}),
        dxl.build_packet(2, dxl.READ, bytes([dxl.GOAL_POSITION, 2])),
        dxl.build_packet(dxl.BROADCAST_ID, dxl.WRITE, bytes([dxl.TORQUE_ENABLE, 1])),
        dxl.build_packet(3, dxl.WRITE, bytes([dxl.CW_ANGLE_LIMIT, 0, 2])),  # cw limit 512
        _goal_sync_write({1: 5, 3: 200}),  # below servo 3's new cw limit: clamped
        dxl.build_packet(3, dxl.READ, bytes([dxl.GOAL_POSITION, 2])),
        _goal_sync_write({1: 7})[:-1] + b"\x00",  # bad checksum: ignored by everyone
    ]
    whole, split = make_bus(1, 2, 3, delay=10), make_bus(1, 2, 3, delay=10)
    t = 0.0
    for packet in packets:
        t += len(packet) * 10.0
        fast = whole.transmit(packet, t)
        slow: list[dxl.Reply] = []
        for k, byte in enumerate(packet):
            slow += split.transmit(bytes([byte]), t - (len(packet) - 1 - k) * 10.0)
        assert fast == slow, packet.hex(" ")
    for a, b in zip(whole.servos, split.servos, strict=True):
        assert a.table == b.table and a.stats == b.stats
    assert whole.servo(3).goal_position == 512 and whole.servo(1).goal_position == 5
    assert whole.servo(2).stats.bad_checksum == 1
