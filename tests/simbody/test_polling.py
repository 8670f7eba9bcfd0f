"""Standing answers to the servo polls: the emulators' own bytes and timing, and a simulated
robot answering from them exactly as one answering every packet in Python."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from firmware_bridge.native import SIM_LIBRARY
from firmware_bridge.sim.library import SimLibrary
from firmware_bridge.sim.robot import SimRobot
from firmware_bridge.simbody import World
from firmware_bridge.simbody import dynamixel as dxl
from firmware_bridge.simbody.polling import REQUEST_LEN, PollAnswers

POLL = (dxl.PRESENT_POSITION, 6)


def answers_after(world: World, steps: int = 3) -> PollAnswers:
    for bus in world.buses:
        bus.last_read = POLL
    for _ in range(steps):
        world.step()
    polls = PollAnswers(world)
    polls.rebuild()
    assert polls.fill()
    return polls


def replies_of(polls: PollAnswers, bus: int) -> list[tuple[bytes, bytes, int]]:
    """(request, reply, delay) per record, the tails put in as the library does."""
    (records,) = [r for r in polls.buses if r.bus == bus]
    size = REQUEST_LEN + records.reply_len
    out = []
    for k in range(records.count):
        record = records.records[k * size:(k + 1) * size]
        tail = polls.tails[records.start + k].tobytes()
        reply = record[REQUEST_LEN:size - len(tail)] + tail
        out.append((record[:REQUEST_LEN], reply, records.delays_us[k]))
    return out


def test_the_answers_are_the_emulators_replies_with_their_timing() -> None:
    world = World(seed=3)
    world.push(60.0, 30.0, 0.05)  # moving joints: speeds and loads in both directions
    overloaded = world.buses[1].servos[2]
    overloaded.write_params(bytes([dxl.TORQUE_LIMIT, 5, 0]))  # any real load overloads it
    polls = answers_after(world, steps=20)
    assert [r.count for r in polls.buses] == [len(b.servos) for b in world.buses]
    errors = set()
    for b, bus in enumerate(world.buses):
        for request, reply, delay in replies_of(polls, b):
            (emulated,) = bus.transmit(request, 1000.0)
            assert reply == emulated.data
            assert 1000.0 + delay == emulated.start_us
            errors.add(dxl.parse_status(reply).error)
    assert errors == {0, dxl.ERR_OVERLOAD}
    signs = {int.from_bytes(r[7:9], "little") >> 10 for b in (0, 1) for _, r, _ in
             replies_of(polls, b)}
    assert signs == {0, 1}  # negative and positive speeds were encoded


def test_servos_that_would_not_answer_alone_get_no_answer() -> None:
    world = World(seed=0)
    bus = world.buses[0]
    bus.servos[1].write_params(bytes([dxl.STATUS_RETURN_LEVEL, 0]))
    bus.servos[3].write_params(bytes([dxl.ID, bus.servos[4].servo_id]))  # two servos, one ID
    polls = answers_after(world)
    answered = {int(request[2]) for request, _, _ in replies_of(polls, 0)}
    assert answered == {s.servo_id for s in bus.servos} - {
        bus.servos[1].servo_id, bus.servos[4].servo_id}


def test_changes_of_a_table_or_the_polled_read_make_the_answers_stale() -> None:
    world = World(seed=0)
    polls = answers_after(world)
    assert not polls.stale()
    world.step()
    assert not polls.stale()  # only the tails change with a step
    assert polls.fill() and not polls.fill()
    world.servos[0].write_params(bytes([dxl.TORQUE_ENABLE, 0]))
    assert polls.stale()
    polls.rebuild()
    world.buses[1].last_read = (dxl.PRESENT_POSITION, 2)
    assert polls.stale()
    polls.rebuild()
    assert polls.buses == []  # the buses poll different ranges: the byte-level path answers


def test_booked_answers_leave_the_statistics_and_tables_of_answered_reads() -> None:
    world = World(seed=0)
    polls = answers_after(world)
    servo = world.buses[0].servos[0]
    twin = World(seed=0)
    for bus in twin.buses:
        bus.last_read = POLL
    for _ in range(3):
        twin.step()
    request = dxl.build_packet(servo.servo_id, dxl.READ, bytes(POLL))
    for _ in range(2):
        twin.buses[0].transmit(request, 0.0)
    polls.hits[:] = 0
    polls.note_hits(filled_sent=True)  # the carrier took the tails filled for this step
    polls.hits[0] = 2  # and answered the first servo twice from them
    polls.note_hits(filled_sent=False)
    assert polls.book() == {0: 2}
    assert world.buses[0].stats == twin.buses[0].stats
    assert servo.stats == twin.buses[0].servos[0].stats
    assert servo.table == twin.buses[0].servos[0].table


def run_robot(library_path: Path, canned: bool, seconds: float, live: bool = True
              ) -> dict[str, object]:
    with SimLibrary.claim(library_path) as library:
        if not (library.has_canned_replies and library.has_live_servos
                and library.has_adc_model):
            pytest.fail(f"{library_path} has no fwsim_adc_feed_sensed: rebuild the firmware "
                        "(`.venv/bin/pip install -e .`)")
        library.init(None)
        robot = SimRobot(library, seed=5, canned_replies=canned, library_values=live)
        assert robot._adc_in_library == live
        assert robot._live == (canned and live)
        try:
            for cycle in range(round(seconds * 100)):
                if cycle == 50:
                    robot.push(40.0, 90.0, 0.1)
                if cycle == 80:  # a table write in the middle of a run
                    robot.world.servos[4].write_params(bytes([dxl.TORQUE_LIMIT, 0, 2]))
                robot.advance_us(10_000)
            return {
                "state": robot.world.state_vector(),
                "bus": [b.stats for b in robot.world.buses],
                "servos": [s.stats for s in robot.world.servos],
                "tables": [bytes(s.table) for s in robot.world.servos],
                "packets": list(robot.bus_packets),
                "truth": robot.ground_truth(),
            }
        finally:
            robot.close()


@pytest.mark.parametrize("live", [True, False], ids=["values-in-C", "values-by-numpy"])
# The byte-level run computes its ADC samples with numpy, the one with values-in-C in the
# library: the equal trajectories check both the replies and the samples.
def test_a_robot_answering_from_the_library_runs_exactly_as_the_byte_level_one(
        native_file: Callable[[str], Path], live: bool) -> None:
    path = native_file(SIM_LIBRARY)
    fast = run_robot(path, canned=True, seconds=1.5, live=live)
    slow = run_robot(path, canned=False, seconds=1.5, live=False)  # all in Python
    assert np.array_equal(fast.pop("state"), slow.pop("state"))
    assert fast == slow
    replies = sum(s.replies for s in fast["bus"])  # type: ignore[attr-defined]
    assert math.isclose(replies / 150, 27.3, abs_tol=0.1)  # the bus timing model's figure
