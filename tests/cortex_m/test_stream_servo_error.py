"""The emulated Cortex-M3 streams at the control rate, drives its servo buses, and logs errors.

A stream of the cycle counter over the PC UART must arrive without a sequence gap, one sample per
control cycle. The two servo UARTs are connected over TCP to the Python Dynamixel servo emulator
(``firmware_bridge.servo_bridge``): the firmware's own bus master, through the robot layer and the
platform's half-duplex bus hooks, must get every servo's present position back, and the goals it
sent must come back as those positions. A write-protected parameter store makes PARAM_SAVE fail
with STORAGE_ERROR and an ERROR log.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from stream_support import Collector
from wait_support import wait_for

from firmware_bridge.errors import RemoteError
from firmware_bridge.protocol import LogLevel, LogMessage, Status
from firmware_bridge.qemu import QemuBoard, connect_when_up
from firmware_bridge.schemes import open_target
from firmware_bridge.servo_bridge import ServoBridge
from firmware_bridge.simbody.joints import JOINTS, UNIT_RAD
from firmware_bridge.stream import Streamer
from workbench.acquire.session import Session

DEADLINE_S = 30.0



def test_a_stream_at_the_control_rate_has_no_gaps(target, program) -> None:
    node = program.resolve("sched_stats.cycle_counter")
    streamer = Streamer(target)
    sink = Collector(DEADLINE_S)
    handle = streamer.configure(0, [(node.address, node.size)], divider=1, sink=sink)
    streamer.start([handle])
    sink.wait_for(150)
    streamer.stop([handle])
    streamer.close()
    counters = np.concatenate(sink.samples).view("<u4").reshape(-1).astype(np.int64)
    # Every control cycle sampled once: the firmware's own counter steps by exactly one.
    assert set(np.diff(counters)) == {1}
    assert handle.stats.lost_samples == 0
    assert streamer.bad_records == 0
    info = streamer.info()
    assert info.streams[0].records_dropped == 0
    assert target.stats.lost_frames == 0


def test_servo_buses_on_uart1_and_uart2_answer_through_the_bus_master(image, program) -> None:
    with ServoBridge() as bridge, QemuBoard.start(image.elf, servo=bridge.chardevs) as board, \
            connect_when_up(board.url, open_target, timeout=2.0) as target:
        assert bridge.wait_connected(10), [s.errors for s in bridge.stats]
        session = Session(program, target)
        # QEMU's TCP path adds host latency to each reply that a wire does not have: allow for
        # it on top of the servos' 500 us return delay, or most replies come in late.
        target.params.set("robot.servo_reply_timeout_us", 5000)
        valid = wait_for(lambda: all(v := session.read("robot_present_valid")) and v,
                         "every servo's present position", DEADLINE_S)
        assert len(valid) == len(JOINTS)
        # Both emulated buses heard the bus master: SYNC_WRITEs and READs, and answered them.
        for index, stats in enumerate(bridge.stats):
            assert stats.replies > 0 and stats.bytes_in > 0, (index, stats)
            assert bridge.buses[index].stats.garbage_bytes == 0
        assert session.read("cm_uarts[1].rx_overruns") == 0
        assert session.read("cm_uarts[2].rx_overruns") == 0
        assert session.read("cm_servo_buses[0].turnarounds") > 0
        assert session.read("cm_servo_buses[1].turnarounds") > 0
        # Torque is on at start: the ideal servos report the goal the firmware sent them (the
        # motion pipeline's targets, steady once it has settled) to within one position unit.
        assert session.read("robot_torque_enabled") == 1

        def matches() -> bool:
            target_before = session.read("robot_joint_target")
            present = session.read("robot_joint_present")
            return all(math.isclose(p, t, abs_tol=1.01 * UNIT_RAD)
                       for p, t in zip(present, target_before, strict=True))

        wait_for(matches, "present positions equal to the goals sent", DEADLINE_S)
        cycles = session.read("sched_stats.cycle_counter")
        wait_for(lambda: session.read("sched_stats.cycle_counter") > cycles + 5,
                 "more control cycles", DEADLINE_S)
        # Status queries fit into a cycle beside the position reads. A cycle in which an
        # emulated servo answered late (the emulator is a thread of this loaded host, its
        # replies cross QEMU's TCP path) spends its time on the timeout instead, and a cycle in
        # which QEMU itself got no CPU (its clock follows the host's) has no bus time at all:
        # neither says anything about the bus master, so the test waits for five cycles in
        # which every servo answered in time and status queries were answered beside them.
        seen: list[tuple[int, int]] = []

        def in_time() -> bool:
            queries = session.read("robot_bus_stats")
            seen.append((queries["status_queries"], queries["timeouts"]))
            return sum(timeouts == 0 and status >= 1 for status, timeouts in seen) >= 5

        wait_for(in_time, "five cycles with status queries answered in time", DEADLINE_S)
        print(f"status queries and timeouts per cycle on the emulated MCU: {seen}")


def test_a_write_protected_store_fails_param_save_with_an_error_log(messages, program) -> None:
    target, received = messages
    session = Session(program, target)
    session.write("cm_storage_write_protect", "1")
    with pytest.raises(RemoteError) as failed:
        target.params.save()
    assert failed.value.status == Status.STORAGE_ERROR
    errors = wait_for(lambda: [m for m in received
                               if isinstance(m, LogMessage) and m.level == LogLevel.ERROR],
                      "an ERROR log", 10)
    assert errors[0].text.startswith("storage: write of ")
    assert errors[0].text.endswith("refused, EEPROM write-protected")
    # Lifting the protection makes the same save work; nothing was lost meanwhile.
    session.write("cm_storage_write_protect", "0")
    target.params.set("core.led_blink_ms", 260)
    target.params.save()
    target.params.defaults()
    target.params.load()
    assert target.params.get("core.led_blink_ms") == 260
