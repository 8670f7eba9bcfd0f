"""Live experiments: steps, pulses and pushes on a connected target, recorded by streaming.

On the in-process ``sim://`` (one target for the module: a process has one) and on the POSIX
firmware over a real TCP socket, so "any target" is shown on a non-simulated one too. Every
metric is recomputed here from the recorded arrays with plain loops, independently of
``metrics.response``'s vectorised code. A firmware killed during a run ends it at once: the
recording notices the lost link, and the user hears that the step was not taken back.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest
from load_support import WINDOW_THREADS, ThreadClock
from wait_support import wait_for

from firmware_bridge.errors import LinkError, RequestTimeout, TargetError
from firmware_bridge.links import open_link
from firmware_bridge.native import POSIX_EXECUTABLE, POSIX_MAP
from firmware_bridge.protocol import Command
from firmware_bridge.schemes import open_target
from firmware_bridge.stream import StreamLimits
from firmware_bridge.target import Target
from workbench.acquire.acquisition import Acquisition, ChannelSpec
from workbench.acquire.buffers import SampleStore
from workbench.acquire.recording import Recording
from workbench.acquire.session import Session
from workbench.acquire.timebase import cycle_period_s
from workbench.introspect.program import Program
from workbench.tuning import controllers as ctl
from workbench.tuning import live
from workbench.tuning.experiments import TILT, PushSpec, Run, StepSpec

OFFSET = "robot_joints[3].offset_units"  # the left knee's assembly offset, servo units
PRESENT = "robot_joint_present[3]"
LIMIT = "balance.output_limit"
LIMIT_VAR = "balance_state.output_limit"  # where the firmware keeps that parameter


def direct(t: np.ndarray, v: np.ndarray, t0: float, step: float = 0.0,
           band: float | None = None, window: float = 1.5) -> dict[str, float | None]:
    """The documented metrics, computed sample by sample."""
    before = [x for ti, x in zip(t, v, strict=True) if ti < t0]
    after = [(ti, x) for ti, x in zip(t, v, strict=True) if ti >= t0]
    baseline = sum(before) / len(before)
    peak_t, peak = max(((ti, x - baseline) for ti, x in after), key=lambda p: abs(p[1]))
    final = baseline + step
    scale = abs(step) if step else abs(peak)
    band = 0.05 * scale if band is None else band
    settle: float | None = 0.0
    for k, (_ti, x) in enumerate(after):
        if abs(x - final) > band:
            settle = None if k == len(after) - 1 else after[k + 1][0] - t0
    inside = [(x - final) ** 2 for ti, x in after if ti <= t0 + window + 1e-12]
    return {"baseline": baseline, "peak": peak, "peak_time_s": peak_t - t0,
            "settling_time_s": settle, "rms": math.sqrt(sum(inside) / len(inside))}


def assert_metrics_match(run: Run, channel: str, step: float = 0.0,
                         band: float | None = None) -> None:
    m = run.metrics[channel]
    expected = direct(run.t, run.channels[channel], run.event_s, step, band)
    assert m.baseline == pytest.approx(expected["baseline"], abs=1e-9)
    assert m.peak == pytest.approx(expected["peak"], abs=1e-9)
    assert m.peak_time_s == pytest.approx(expected["peak_time_s"], abs=1e-9)
    assert m.rms == pytest.approx(expected["rms"], abs=1e-9)
    if expected["settling_time_s"] is None:
        assert m.settling_time_s is None
    else:
        assert m.settling_time_s == pytest.approx(expected["settling_time_s"], abs=1e-9)


def assert_streamed_on_cycles(run: Run) -> None:
    assert run.summary["target_mode"] == "stream"
    assert run.summary["lost_samples"] == 0
    # The firmware's cycle counter is the time base: one sample per 10 ms cycle, no gaps.
    assert np.allclose(np.diff(run.t), 0.01, atol=1e-9)


def streams_in_use(target: Target) -> int:
    limits = StreamLimits.decode(target.request(Command.STREAM_INFO))
    return sum(1 for s in limits.streams if s.state != 0)


class _Timed:
    """What a write's timing is judged by: each write's counter reads (``live._write``), the
    time the threads serving it were kept waiting for a CPU meanwhile, and each recorded
    block's arrival on the host's clock (``Recording._on_block``)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.writes: list[tuple[int, int]] = []  # (cycle read before the write, window)
        self.kept_s: list[float] = []  # per write: their waits for a CPU, summed
        self.blocks: list[tuple[float, float]] = []  # (arrival, newest sample's target time)
        write, on_block = live._write, Recording._on_block

        def timed_write(stepper, value, clock, events, brackets) -> float:
            serving = [t for t in threading.enumerate() if t.name in WINDOW_THREADS]
            threads = ThreadClock(threading.current_thread(), *serving).start()
            stamp = write(stepper, value, clock, events, brackets)
            self.kept_s.append(threads.stop().waited_total_s)
            self.writes.append((round(stamp / clock.period_s), brackets[-1]))
            return stamp

        def timed_block(recording, group, times, values) -> None:
            self.blocks.append((time.monotonic(), float(times[-1])))
            on_block(recording, group, times, values)

        monkeypatch.setattr(live, "_write", timed_write)
        monkeypatch.setattr(Recording, "_on_block", timed_block)

    def arrival(self, stamp_s: float) -> float:
        """How long after the firmware's cycle at ``stamp_s`` the first block reaching it
        arrived, beyond the quickest delivery of the run (in s): the host's measured delay."""
        quickest = min(at - newest for at, newest in self.blocks)
        return next(at for at, newest in self.blocks if newest >= stamp_s - 1e-9) - (
            stamp_s + quickest)


# ----- sim:// -----------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def sim(native_file) -> Iterator[tuple[Target, Session, object]]:
    port = open_link("sim://?storage=none")
    target = Target(port, url="sim://")
    program = Program.load(target.elf_path)
    yield target, Session(program, target), port.robot
    target.close()


def test_step_and_pulse_on_sim_match_their_recorded_arrays(sim, monkeypatch) -> None:
    target, session, robot = sim
    timed = _Timed(monkeypatch)
    found = ctl.discover(target.params.list())
    # A plot already streams a variable on the same target: it must keep every sample.
    store = SampleStore()
    plots = Acquisition(session, store, mode="stream")
    plots.reconfigure([ChannelSpec("sched_stats.cycle_counter")])
    try:
        step = live.run_live(StepSpec(OFFSET, 10.0, None, 0.3, 1.2), target, session,
                             record=[PRESENT, "robot_gyro_rad_s[1]"], controllers=found,
                             robot=robot)
        pulse = live.run_live(StepSpec(LIMIT, -0.05, 0.3, 0.3, 1.2), target, session,
                              controllers=found, robot=robot)
        plot_stats = plots.stats()
        counter = store.view("sched_stats.cycle_counter")
    finally:
        plots.stop()
    assert plot_stats.lost == 0
    counts = np.asarray(counter[1])
    assert np.all(np.diff(counts) == 1)  # the plot's stream went on, sample after sample

    assert_streamed_on_cycles(step)
    v = step.channels[OFFSET]
    assert np.all(v[step.t < step.event_s] == 0.0) and v[-1] == 10.0
    # The write took at most two cycles, and one more for each cycle its threads (this one,
    # the link's reader, the simulated robot's: a request passes through each in turn) were
    # kept from a CPU meanwhile.
    assert step.summary["write_window_cycles"] <= 2 + math.ceil(timed.kept_s[0] / 0.01), (
        step.summary, timed.kept_s)
    assert_metrics_match(step, OFFSET, step=10.0)
    assert_metrics_match(step, PRESENT)
    assert_metrics_match(step, TILT, band=2.0)
    # The knee servo followed its new zero: 10 units of 0.293 ° each, within a unit.
    assert abs(step.metrics[PRESENT].peak) == pytest.approx(math.radians(10 * 300 / 1024),
                                                            abs=math.radians(0.3))
    assert session.read(OFFSET) == 0  # restored after the run

    assert_streamed_on_cycles(pulse)
    limit = pulse.channels[LIMIT]
    base = pulse.summary["base"]
    during = (pulse.t > pulse.event_s) & (pulse.t <= pulse.event_s + 0.3)
    assert np.allclose(limit[during], base - 0.05, atol=1e-6)
    assert limit[-1] == pytest.approx(base)
    assert_metrics_match(pulse, LIMIT)
    # Each controller's terms were streamed alongside; output = p + i + d within the limit.
    terms = ["balance_state.pid[0].p", "balance_state.pid[0].i", "balance_state.pid[0].d"]
    total = sum(pulse.channels[n] for n in terms)
    out = pulse.channels["balance_state.pid[0].output"]
    inside = np.abs(total) < base - 0.05 - 1e-3
    assert np.allclose(out[inside], total[inside], atol=1e-6)
    assert target.params.get(LIMIT) == pytest.approx(base)
    assert streams_in_use(target) == 0  # the run's stream is gone, the plot's stopped


def test_plots_rebuilt_during_an_experiment_leave_its_stream_alone(sim) -> None:
    # Opening another ELF or changing the plotted rates rebuilds the plots' streams while an
    # experiment may be recording on one of its own: it must lose nothing.
    target, session, robot = sim
    specs = [ChannelSpec("sched_stats.cycle_counter"), ChannelSpec("walk_state.sway", 2)]
    plots = [Acquisition(session, SampleStore(), mode="stream")]
    plots[0].reconfigure(specs)
    rebuilt: list[int] = []

    def rebuild_once() -> int:
        plots[-1].stop()
        plots.append(Acquisition(session, SampleStore(), mode="stream"))
        plots[-1].reconfigure(specs)
        return streams_in_use(target)

    # Four rebuilds must land inside the experiment: it records for three times as long as
    # four took here just now, in the target's time (1.2 s at least), so a loaded machine
    # that slows the rebuilds lengthens the run instead of ending it under them.
    first = target.status.get().cycle_counter
    assert [rebuild_once() for _ in range(4)] == [2, 2, 2, 2]  # the plots' two, no other
    took_s = (target.status.get().cycle_counter - first) * cycle_period_s(target)
    seconds = max(1.2, 3 * took_s)

    def rebuild() -> None:
        # The experiment's own stream is the third one running.
        wait_for(lambda: streams_in_use(target) == 3, "the experiment's stream", 10.0)
        for _ in range(4):
            rebuilt.append(rebuild_once())

    worker = threading.Thread(target=rebuild)
    worker.start()
    try:
        run = live.run_live(StepSpec(OFFSET, 10.0, None, 0.3, seconds), target, session,
                            controllers=ctl.discover(target.params.list()), robot=robot)
    finally:
        worker.join()
        plots[-1].stop()
    # Each rebuild found the experiment still recording beside the plots' two streams.
    assert rebuilt == [3, 3, 3, 3]
    assert_streamed_on_cycles(run)
    assert run.channels[OFFSET][-1] == 10.0


def test_live_push_on_sim_records_truth_on_the_cycle_time_base(sim) -> None:
    target, session, robot = sim
    run = live.run_live(PushSpec(10.0, 0.0, 0.1, 0.4, 1.6), target, session, robot=robot)
    assert_streamed_on_cycles(run)
    assert run.event_s == pytest.approx(0.4, abs=1e-9)  # applied at exactly its cycle
    tilt = run.channels[TILT]
    assert np.isfinite(tilt).all()  # a truth sample for every streamed cycle
    assert_metrics_match(run, TILT, band=2.0)
    assert not run.fell and run.summary["recovery_time_s"] == run.metrics[TILT].settling_time_s
    # The push moved the robot: the peak is well above the standing sway (< 0.5 °).
    assert abs(run.metrics[TILT].peak) > 1.0
    assert robot.after_step is None  # the truth hook is gone


def test_cancel_restores_the_variable(sim) -> None:
    target, session, _robot = sim
    token = live.CancelToken()
    box: dict[str, BaseException] = {}

    def go() -> None:
        try:
            live.run_live(StepSpec(OFFSET, 5.0, None, 0.1, 30.0), target, session,
                          record=[PRESENT], cancel=token)
        except BaseException as exc:  # handed to the test thread
            box["error"] = exc

    worker = threading.Thread(target=go)
    worker.start()
    deadline = threading.Event()
    for _ in range(200):  # until the step has been written (at most 10 s)
        if session.read(OFFSET) == 5:
            break
        deadline.wait(0.05)
    assert session.read(OFFSET) == 5
    token.cancel()
    worker.join(timeout=10)
    assert isinstance(box.get("error"), live.Cancelled)
    assert session.read(OFFSET) == 0
    assert streams_in_use(target) == 0


# ----- the POSIX firmware over TCP --------------------------------------------------------------

@pytest.fixture
def posix(posix_firmware, native_file) -> Iterator[tuple[Target, Session]]:
    firmware = posix_firmware("tcp")
    program = Program.load(native_file(POSIX_EXECUTABLE), native_file(POSIX_MAP))
    with open_target(firmware.url) as target:
        yield target, Session(program, target)


def test_steps_on_the_posix_firmware_over_tcp(posix, monkeypatch) -> None:
    target, session = posix
    assert target.url.startswith("socket://")
    found = ctl.discover(target.params.list())
    timed = _Timed(monkeypatch)
    pulse = live.run_live(StepSpec(OFFSET, 10.0, 0.2, 0.2, 0.8), target, session,
                          controllers=found)
    assert_streamed_on_cycles(pulse)
    assert pulse.summary["fell"] is None  # no body: nothing can tell
    assert_metrics_match(pulse, OFFSET)
    v = pulse.channels[OFFSET]
    assert v.max() == 10.0 and v[-1] == 0.0
    # 20 cycles high (0.2 s) at least, counted from the cycle the first write had surely
    # landed by; host timing may stretch it, never shrink it. By how much is measured, not
    # guessed (a loaded host hears of the 20th cycle late): the end write was asked for within
    # its own round trips (its window) and two cycles of hearing that the 0.2 s were over,
    # and the firmware held the value exactly between the writes.
    high = int((v == 10.0).sum())
    (up, up_window), (down, down_window) = timed.writes
    due = up + up_window + 20
    assert down >= due and high >= 20
    heard = timed.arrival(due * 0.01)
    assert down - due <= heard / 0.01 + down_window + 2, (high, timed.writes, heard)
    assert down - up - up_window - 1 <= high <= down - up + down_window + 1, (high, timed.writes)

    step = live.run_live(StepSpec(LIMIT, -0.05, None, 0.2, 0.8), target, session,
                         record=[LIMIT_VAR])
    assert_streamed_on_cycles(step)
    streamed = step.channels[LIMIT_VAR]
    base = step.summary["base"]
    assert_metrics_match(step, LIMIT_VAR)
    assert streamed[-1] == pytest.approx(base - 0.05, abs=1e-6)
    # The firmware's own variable shows the write in the first cycles after the event time.
    first = step.t[np.flatnonzero(np.abs(streamed - base) > 1e-6)[0]]
    assert step.event_s < first <= step.event_s + 0.01 * (step.summary["write_window_cycles"]
                                                            + 1) + 1e-9
    assert target.params.get(LIMIT) == pytest.approx(base)
    assert session.read(OFFSET) == 0

    polled = live.run_live(StepSpec(OFFSET, -3.0, None, 0.2, 0.8), target, session,
                           record=[OFFSET], mode="poll")
    assert polled.summary["target_mode"] == "poll"
    assert polled.summary["timebase"] == "cycle counter"
    assert_metrics_match(polled, OFFSET, step=-3.0)
    assert polled.channels[OFFSET][-1] == -3.0 and session.read(OFFSET) == 0


def test_refused_experiments_change_nothing(posix) -> None:
    target, session = posix
    limit_before = target.params.get(LIMIT)
    cases = [
        (StepSpec("no_such_thing", 1.0), "no parameter or variable named 'no_such_thing'"),
        (StepSpec(LIMIT, 5.0), r"outside its registered range 0\.\.0\.5"),
        (StepSpec(OFFSET, 0.5), r"is an integer \(int16_t\)"),
        (StepSpec(OFFSET, 40000.0), "does not fit"),
        (StepSpec("fw_identity", 1.0), r"fw_identity is read-only \(\.rodata\)"),
        (StepSpec("balance_state", 1.0), "a step needs an integer or a floating-point"),
    ]
    for spec, message in cases:
        with pytest.raises(live.LiveError, match=message):
            live.run_live(spec, target, session, record=[OFFSET])
    with pytest.raises(live.LiveError, match="needs the simulated body"):
        live.run_live(PushSpec(5.0), target, session)
    assert target.params.get(LIMIT) == limit_before
    assert session.read(OFFSET) == 0
    assert streams_in_use(target) == 0  # not even a stream was configured


def test_a_firmware_killed_during_an_experiment_ends_it_at_once(posix_firmware,
                                                                native_file) -> None:
    firmware = posix_firmware("tcp")
    program = Program.load(native_file(POSIX_EXECUTABLE), native_file(POSIX_MAP))
    box: dict[str, BaseException] = {}
    with open_target(firmware.url) as target:
        session = Session(program, target)

        def go() -> None:
            try:
                live.run_live(StepSpec(OFFSET, 5.0, None, 0.1, 30.0), target, session,
                              record=[PRESENT])
            except BaseException as exc:  # handed to the test thread
                box["error"] = exc

        worker = threading.Thread(target=go)
        worker.start()
        wait_for(lambda: session.read(OFFSET) == 5, "the step written")
        firmware.kill()
        worker.join(timeout=30)
        assert not worker.is_alive()
    error = box.get("error")
    # The change could not be taken back, and the user hears it ...
    assert isinstance(error, TargetError) and "was NOT restored to 0" in str(error)
    # ... after the run noticed the lost link itself, not a stall seconds later: the first
    # notice is the recording's ("lost during the recording") or, when the kill lands while
    # the step's write brackets it with counter reads, that request's ("link lost"); a stall
    # would be a TargetError ("no stream samples"), a silent firmware a RequestTimeout.
    first = error.__cause__.__context__ if error.__cause__ is not None else None
    assert isinstance(first, LinkError) and not isinstance(first, RequestTimeout), repr(first)
    assert ("lost during the recording" in str(first)
            or "link lost: read failed" in str(first)), first
