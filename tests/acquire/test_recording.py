"""The one engine's bounded recording: polled on a memory-only target, streamed beside the plots.

On a memory-only target (no handshake, no streaming: what a GDB server offers) a recording polls
with the cycle counter in the same READ_MANY, keeps one sample per cycle however fast it polls,
and stops waiting at once when the link is lost or after its stall time when the target stops
counting. On ``sim://`` the recording's stream takes the highest free index beside the plots'
streams, which go on without a gap, and falls back to polling when no index is free.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
import pytest
from memory_target import MemoryTarget
from wait_support import wait_for

from firmware_bridge.errors import LinkError, TargetError
from firmware_bridge.native import POSIX_EXECUTABLE, POSIX_MAP
from firmware_bridge.schemes import open_target
from firmware_bridge.stream import Streamer, StreamError
from workbench.acquire.acquisition import Acquisition
from workbench.acquire.buffers import SampleStore
from workbench.acquire.channels import ChannelSpec, resolve_channels
from workbench.acquire.recording import Recording
from workbench.acquire.session import Session
from workbench.acquire.timebase import CYCLE_COUNTER_PATH
from workbench.introspect.program import Program

OFFSET = "robot_joints[3].offset_units"


@pytest.fixture(scope="module")
def posix_program(native_file) -> Program:
    return Program.load(native_file(POSIX_EXECUTABLE), native_file(POSIX_MAP))


@pytest.fixture
def memory(posix_program: Program) -> Iterator[tuple[MemoryTarget, Session]]:
    counter = posix_program.resolve(CYCLE_COUNTER_PATH).address
    target = MemoryTarget(counter)
    yield target, Session(posix_program, target)
    target.close()


def test_a_memory_only_target_is_polled_on_its_cycle_counter(memory) -> None:
    _target, session = memory
    channels = resolve_channels(session, [ChannelSpec(CYCLE_COUNTER_PATH), ChannelSpec(OFFSET)])
    # Four polls per 10 ms cycle: the repeats of a cycle must not become samples.
    recording = Recording(session, channels, mode="auto", poll_hz=400.0)
    assert recording.mode == "poll"
    assert recording.clock.counts_cycles
    start = recording.start()
    recording.wait_until(start + 0.3)
    recording.stop()
    polls = recording.engine.polls
    t, rows = recording.result()
    assert polls > len(t)  # polled more often than the counter moved
    assert np.all(np.diff(t) > 0)
    # Each sample is stamped with the counter read in the same READ_MANY as the values.
    assert np.allclose(rows[:, 0] * 0.01, t)
    assert np.all(rows[:, 1] == 0.0)
    assert t[-1] >= start + 0.3 - 1e-9


def test_a_recording_stops_waiting_when_the_link_is_lost(memory) -> None:
    target, session = memory
    channels = resolve_channels(session, [ChannelSpec(OFFSET)])
    recording = Recording(session, channels, stall_s=600.0)  # a stall would wait 10 minutes
    start = recording.start()
    recording.wait_until(start + 0.05)
    target.kill()
    with pytest.raises(LinkError, match="link was lost during the recording"):
        recording.wait_until(start + 600.0)
    recording.stop()
    assert recording.result()[0][-1] >= start + 0.05  # what came before the loss is kept


def test_a_recording_of_a_target_that_stopped_counting_stalls(memory) -> None:
    target, session = memory
    channels = resolve_channels(session, [ChannelSpec(OFFSET)])
    recording = Recording(session, channels, stall_s=0.3)
    start = recording.start()
    recording.wait_until(start + 0.05)
    target.freeze()  # it still answers, but every poll sees the same cycle
    reads = target.reads
    with pytest.raises(TargetError, match=r"no poll samples for 0\.3 s"):
        recording.wait_until(start + 600.0)
    recording.stop()
    assert target.reads > reads  # it was polled all along


def test_plots_poll_a_memory_only_target_on_target_time(memory) -> None:
    _target, session = memory
    store = SampleStore()
    plots = Acquisition(session, store, poll_hz=40.0)
    assert plots.mode == "poll"
    plots.reconfigure([ChannelSpec(CYCLE_COUNTER_PATH)])
    wait_for(lambda: store.count(CYCLE_COUNTER_PATH) >= 10, "polled samples")
    plots.stop()
    t, v = store.view(CYCLE_COUNTER_PATH)
    assert np.allclose(v * 0.01, t)
    with pytest.raises(TargetError, match="does not stream"):
        Acquisition(session, store, mode="stream")


def streams_running(target) -> dict[int, int]:
    """Index -> divider of every stream the firmware has configured or running."""
    return {s.index: s.divider for s in Streamer(target).info().streams if s.state != 0}


def test_a_recording_streams_on_the_highest_free_index_beside_the_plots(sim_url: str) -> None:
    with open_target(sim_url) as target:
        session = Session(Program.load(target.elf_path), target)
        store = SampleStore()
        plots = Acquisition(session, store, mode="stream")
        plots.reconfigure([ChannelSpec(CYCLE_COUNTER_PATH), ChannelSpec("walk_state.sway", 2)])
        stream_max = Streamer(target).limits.stream_max
        assert stream_max >= 3
        channels = resolve_channels(session, [ChannelSpec(CYCLE_COUNTER_PATH)])
        recording = Recording(session, channels, mode="stream")
        start = recording.start()
        [handle] = recording.engine.streams
        assert handle.index == stream_max - 1  # the plots number theirs from 0
        assert sorted(h.index for h in plots.stats().streams) == [0, 1]
        recording.wait_until(start + 0.3)
        # The plots are rebuilt with a third rate meanwhile: they go around the recording.
        plots.reconfigure([ChannelSpec(CYCLE_COUNTER_PATH), ChannelSpec("walk_state.sway", 2),
                           ChannelSpec("sched_stats.uptime_ms", 5)])
        assert streams_running(target)[stream_max - 1] == 1
        recording.wait_until(start + 0.6)
        recording.stop()
        plots.stop()
        t, rows = recording.result()
        assert recording.lost == 0
        assert np.allclose(np.diff(t), 0.01)  # every cycle, none lost across the rebuild
        assert np.allclose(rows[:, 0] * 0.01, t)
        assert streams_running(target) == {}


def test_a_recording_polls_when_every_stream_is_taken(sim_url: str) -> None:
    with open_target(sim_url) as target:
        session = Session(Program.load(target.elf_path), target)
        counter = session.program.resolve(CYCLE_COUNTER_PATH)
        other = Streamer(target)  # another client holds every stream
        for state in other.info().streams:
            other.configure(state.index, [(counter.address + session.bias, 4)])
        channels = resolve_channels(session, [ChannelSpec(CYCLE_COUNTER_PATH)])
        try:
            strict = Recording(session, channels, mode="stream")
            with pytest.raises(StreamError, match="free"):
                strict.start()
            strict.stop()
            recording = Recording(session, channels, mode="auto")
            start = recording.start()
            assert recording.mode == "poll"
            assert recording.note.startswith("streaming refused") and "polled" in recording.note
            recording.wait_until(start + 0.2)
            recording.stop()
        finally:
            other.close()
        t, rows = recording.result()
        assert np.allclose(rows[:, 0] * 0.01, t)  # polled, still on the firmware's cycles
        assert streams_running(target) == {}
