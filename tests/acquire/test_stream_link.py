"""Target-side streaming end to end: sim:// in process and the POSIX firmware over TCP.

Records are decoded by ``firmware_bridge.stream`` from the real firmware: the test checks the
sample values against the firmware's own cycle counter, sequence continuity, the rate against
the control rate, reconfiguration while running, and the refusals of configurations that do
not fit the firmware's buffers or the link budget.
"""

from __future__ import annotations

import time

import numpy as np
import pytest
from stream_support import Collector
from wait_support import wait_for

from firmware_bridge.errors import RemoteError, TargetError
from firmware_bridge.native import POSIX_EXECUTABLE
from firmware_bridge.protocol import Capability, Status
from firmware_bridge.schemes import open_target
from firmware_bridge.stream import Streamer, StreamError, wire_efficiency
from workbench.acquire.acquisition import Acquisition, ChannelSpec
from workbench.acquire.buffers import SampleStore
from workbench.acquire.session import Session
from workbench.introspect.program import Program

DEADLINE_S = 10.0




def _counter(program: Program, session: Session) -> tuple[int, int]:
    node = program.resolve("sched_stats.cycle_counter")
    return node.address + session.bias, node.size


def check_counter_stream(url: str, elf: str | None = None) -> None:
    with open_target(url) as target:
        assert target.hello.capabilities & Capability.STREAMING
        program = Program.load(elf or target.elf_path)
        session = Session(program, target)
        address, size = _counter(program, session)
        streamer = Streamer(target)
        sink = Collector()
        handle = streamer.configure(0, [(address, size)], divider=2, sink=sink)
        assert handle.batch >= 1 and handle.sample_size == 4
        started = time.monotonic()
        streamer.start([handle])
        sink.wait_for(40)
        elapsed = time.monotonic() - started
        streamer.stop([handle])
        times = np.concatenate(sink.times)
        values = np.concatenate(sink.samples).view("<u4").reshape(-1).astype(float)
        period = target.hello.cycle_period_us / 1e6
        # Each sample is the cycle counter itself: target time and value agree exactly.
        assert np.allclose(values * period, times)
        steps = np.diff(values)
        assert np.all(steps == 2), "every 2nd cycle, none missing"
        assert handle.stats.lost_samples == 0
        assert streamer.unknown_records == streamer.bad_records == 0
        # 40 samples at 50 Hz take about 0.8 s of wall clock: the rate follows the control rate.
        rate = handle.stats.samples / elapsed
        assert 0.6 * handle.expected_hz < rate < 1.5 * handle.expected_hz, rate
        streamer.close()


def test_stream_from_sim_is_continuous_at_the_control_rate(sim_url: str) -> None:
    check_counter_stream(sim_url)


def test_stream_over_tcp_to_the_posix_firmware(posix_firmware, native_file) -> None:
    firmware = posix_firmware("tcp")
    check_counter_stream(firmware.url, str(native_file(POSIX_EXECUTABLE)))


def test_oversize_and_over_budget_configurations_are_refused(sim_url: str) -> None:
    with open_target(sim_url) as target:
        program = Program.load(target.elf_path)
        session = Session(program, target)
        address, _ = _counter(program, session)
        streamer = Streamer(target)
        limits = streamer.limits
        big = program.resolve("proto_link")  # any readable block
        base = big.address + session.bias
        # More ranges than the firmware holds.
        ranges = [(base, 1)] * (limits.ranges_max + 1)
        with pytest.raises(StreamError, match="buffers") as info:
            streamer.configure(0, ranges, batch=1)
        assert info.value.status == Status.TOO_LARGE
        # A batch that does not fit one record.
        with pytest.raises(StreamError, match="TOO_LARGE"):
            streamer.configure(0, [(base, 200)], batch=6)
        # Within the buffers, but more bytes per second than the link budget gives streams.
        too_fast = [(base, 250)] * 4  # 1000 bytes every 10 ms
        with pytest.raises(StreamError, match="bandwidth") as info:
            streamer.configure(1, too_fast, batch=1)
        assert info.value.status == Status.OVER_BUDGET
        # Unreadable memory.
        with pytest.raises(RemoteError) as info:
            streamer.configure(0, [(8, 4)], batch=1)
        assert info.value.status == Status.OUT_OF_RANGE
        # Nothing was left configured by the refusals, and a good configuration still works.
        assert all(s.state == 0 for s in streamer.info().streams)
        sink = Collector()
        handle = streamer.configure(0, [(address, 4)], sink=sink)
        streamer.start([handle])
        sink.wait_for(5)
        streamer.close()


def test_reconfiguring_while_running_never_mixes_layouts(sim_url: str) -> None:
    with open_target(sim_url) as target:
        program = Program.load(target.elf_path)
        session = Session(program, target)
        store = SampleStore()
        acquisition = Acquisition(session, store, mode="stream")
        acquisition.reconfigure([ChannelSpec("sched_stats.cycle_counter")])
        deadline = time.monotonic() + DEADLINE_S
        while store.count("sched_stats.cycle_counter") < 20:
            assert time.monotonic() < deadline, "no samples"
            time.sleep(0.02)
        acquisition.reconfigure([ChannelSpec("sched_stats.uptime_ms"),
                                 ChannelSpec("sched_stats.cycle_counter")])
        while store.count("sched_stats.uptime_ms") < 20:
            assert time.monotonic() < deadline, "no samples after reconfiguring"
            time.sleep(0.02)
        stats = acquisition.stats()
        acquisition.stop()
        t, cycles = store.view("sched_stats.cycle_counter")
        assert np.allclose(cycles * 0.01, t)  # the counter's column never got uptime bytes
        _, uptime = store.view("sched_stats.uptime_ms")
        assert np.all(np.diff(uptime) >= 0)
        assert stats.lost == 0


def test_plots_take_free_streams_and_leave_another_clients_running(sim_url: str) -> None:
    # A tuning experiment records on a stream of its own beside the plots; the plots must
    # configure around it, not over it.
    with open_target(sim_url) as target:
        program = Program.load(target.elf_path)
        session = Session(program, target)
        address, size = _counter(program, session)
        other = Streamer(target)
        sink = Collector()
        held = other.configure(0, [(address, size)], sink=sink)
        other.start([held])
        store = SampleStore()
        acquisition = Acquisition(session, store, mode="stream")

        def plots_get(n: int) -> None:
            wait_for(lambda: store.count("sched_stats.uptime_ms") >= n, "the plots' samples",
                     DEADLINE_S)

        acquisition.reconfigure([ChannelSpec("sched_stats.uptime_ms")])
        plots_get(20)
        [plots_stream] = acquisition.stats().streams
        assert plots_stream.index != 0
        # Every other index taken too: a second rate has nowhere to go and is refused, and
        # the plots' stream and the other client's stream both keep running.
        for state in other.info().streams:
            if state.state == 0:
                other.configure(state.index, [(address, size)])
        with pytest.raises(TargetError, match="free"):
            acquisition.reconfigure([ChannelSpec("sched_stats.uptime_ms"),
                                     ChannelSpec("sched_stats.cycle_counter", divider=2)])
        plots_get(store.count("sched_stats.uptime_ms") + 20)
        sink.wait_for(sink.count() + 20)
        acquisition.stop()
        other.close()
        values = np.concatenate(sink.samples).view("<u4").reshape(-1).astype(np.int64)
        assert np.all(np.diff(values) == 1)  # never reconfigured under it, nothing lost
        assert held.stats.lost_samples == 0


def test_polling_carries_target_time(sim_url: str) -> None:
    with open_target(sim_url) as target:
        session = Session(Program.load(target.elf_path), target)
        store = SampleStore()
        acquisition = Acquisition(session, store, mode="poll", poll_hz=40)
        acquisition.reconfigure([ChannelSpec("sched_stats.cycle_counter")])
        deadline = time.monotonic() + DEADLINE_S
        while store.count("sched_stats.cycle_counter") < 10:
            assert time.monotonic() < deadline
            time.sleep(0.02)
        acquisition.stop()
        t, v = store.view("sched_stats.cycle_counter")
        assert np.allclose(v * 0.01, t)  # the counter was read in the same READ_MANY
        assert np.all(np.diff(t) > 0)


def test_batching_makes_32_floats_over_90_percent_sample_data() -> None:
    assert wire_efficiency(128, 1) < 0.9  # one sample per frame would not do
    assert wire_efficiency(128, 4) > 0.95
