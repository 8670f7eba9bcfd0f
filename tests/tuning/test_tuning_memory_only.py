"""A live experiment on a memory-only target: stepped by C path, recorded by polling.

The target answers memory requests only (no handshake, parameters or streams, as a GDB server),
so the step is a variable write verified by reading it back, the recording polls with the
firmware's cycle counter in the same READ_MANY, and the event time is that counter read just
before the write. Every figure is checked against the recorded arrays.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from memory_target import MemoryTarget

from firmware_bridge.native import POSIX_EXECUTABLE, POSIX_MAP
from workbench.acquire.session import Session
from workbench.acquire.timebase import CYCLE_COUNTER_PATH
from workbench.introspect.program import Program
from workbench.tuning import live
from workbench.tuning.experiments import StepSpec

OFFSET = "robot_joints[3].offset_units"


@pytest.fixture
def memory(native_file) -> Iterator[tuple[MemoryTarget, Session]]:
    program = Program.load(native_file(POSIX_EXECUTABLE), native_file(POSIX_MAP))
    target = MemoryTarget(program.resolve(CYCLE_COUNTER_PATH).address)
    yield target, Session(program, target)
    target.close()


def test_a_pulse_on_a_memory_only_target_is_polled_on_target_time(memory) -> None:
    target, session = memory
    run = live.run_live(StepSpec(OFFSET, 7.0, 0.2, 0.2, 0.6), target, session,
                        record=[OFFSET, CYCLE_COUNTER_PATH])
    s = run.summary
    assert s["target_mode"] == "poll" and s["timebase"] == "cycle counter"
    assert s["stepped_kind"] == "variable" and "write_window_cycles" in s
    t, counter, v = run.t, run.channels[CYCLE_COUNTER_PATH], run.channels[OFFSET]
    # Run time is target time from the start: the counter read with each sample says so.
    assert np.all(np.diff(t) > 0)
    assert np.allclose(np.diff(counter) * 0.01, np.diff(t))
    # The pulse shows from the first sample after the event for 0.2 s of target time.
    high = v == 7.0
    assert np.all(v[~high] == 0.0) and high.any()
    assert t[high][0] > run.event_s
    assert t[high][0] <= run.event_s + 0.01 * (s["write_window_cycles"] + 1) + 1e-9
    # Taken back once a sample of event + 0.2 s had shown it high: so high for at least that.
    assert t[high][-1] >= run.event_s + 0.2 - 1e-9 and v[-1] == 0.0
    assert session.read(OFFSET) == 0  # restored (and the pulse took it back first)
