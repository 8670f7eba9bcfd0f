"""Experiments on a connected target: a step or pulse on a parameter or a variable, or a push.

``run_live(spec, target, session)`` runs a ``StepSpec`` on any live ``Target`` (the in-process
``sim://``, the POSIX firmware over TCP, a serial board, a ``gdb://`` memory-only target): the
stepped parameter (``Target.param_set``) or variable by C path (``Session.write_node``,
checked and read back) goes to ``base + amplitude`` at ``at_s`` and, for a pulse, back after
``duration_s``; it is restored to ``base`` when the run ends, also on an error or a cancel.
Every check (unknown name, read-only, amplitude outside the registered range or the C type)
happens before the first write, so a refused run changes nothing. The chosen channels are
recorded by target-side streaming on one stream of the firmware's own: the highest index
STREAM_INFO reports free, since the plots number theirs from 0; its own ``Streamer`` listens
beside the plots' one, each keeping its own streams' records. A target that cannot stream is
polled with the read planner, the cycle counter in the same READ_MANY. Samples carry the
firmware's cycle counter; the write's event time is the counter read just before the write
(the write lands after that cycle, so the first sample that can show it is the next). A
``PushSpec`` runs on a ``sim://`` target's body: a hook after every physics step
(``SimRobot.after_step``, on the simulation's own thread) samples the ground truth once per
control cycle, stamped with that cycle (``firmware time // cycle period``, which is the
counter the stream stamps with), and applies the push at exactly its cycle. The ``Run`` gets
its metrics from ``compute_metrics``.
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from firmware_bridge.errors import RemoteError, TargetError
from firmware_bridge.protocol import Capability, MotionModule, ParamType, Status
from firmware_bridge.stream import HEADER, Streamer, StreamError, StreamHandle
from workbench.acquire.channels import ChannelDecoder, NotPlottable
from workbench.acquire.planner import Want, plan_reads, plan_stream
from workbench.acquire.session import Session
from workbench.introspect.program import IntrospectError, Node
from workbench.introspect.values import Codec, ValueInputError

from .controllers import Controller
from .experiments import PushSpec, Run, Spec, StepSpec, compute_metrics
from .simrun import TRUTH_CHANNELS, Cancelled, CancelToken
from .terms import term_paths

CYCLE_COUNTER_PATH = "sched_stats.cycle_counter"
GYRO_PATH = "robot_gyro_rad_s"
JOINT_TARGET_PATH = "robot_joint_target"
STALL_S = 3.0  # no new sample for this long (wall clock): the target stopped answering
DEFAULT_POLL_HZ = 100.0

__all__ = ["CancelToken", "Cancelled", "LiveError", "default_channels", "run_live"]


class LiveError(ValueError):
    """An experiment that cannot run as asked; raised before anything was written."""


# ----- what is stepped ------------------------------------------------------------------------

class _Stepper:
    """One parameter or variable: checked up front, then set, then restored to its base."""

    kind = ""
    name = ""
    base = 0.0
    changed = False

    def set(self, value: float) -> float:
        raise NotImplementedError

    def restore(self) -> None:
        if self.changed:
            self.set(self.base)
            self.changed = False


class _ParamStepper(_Stepper):
    kind = "parameter"

    def __init__(self, target: Any, name: str, amplitude: float) -> None:
        self.target = target
        self.name = name
        info = target.param_info(name)
        if info.read_only:
            raise LiveError(f"parameter {name} is read-only")
        if info.type is ParamType.BOOL:
            raise LiveError(f"parameter {name} is a bool; a step needs a number")
        self.base = float(info.value)
        value = self.base + amplitude
        if info.type is not ParamType.F32 and value != round(value):
            raise LiveError(f"parameter {name} is an integer ({info.type.name}); "
                            f"{self.base:g} {amplitude:+g} is not")
        if not float(info.minimum) <= value <= float(info.maximum):
            raise LiveError(f"{name}: {self.base:g} {amplitude:+g} = {value:g} is outside its "
                            f"registered range {info.minimum:g}..{info.maximum:g}")
        self.is_int = info.type is not ParamType.F32

    def set(self, value: float) -> float:
        self.changed = True
        stored = float(self.target.param_set(self.name, round(value) if self.is_int else value))
        return stored


class _VariableStepper(_Stepper):
    kind = "variable"

    def __init__(self, session: Session, path: str, amplitude: float) -> None:
        self.session = session
        self.name = path
        node = session.resolve(path)
        var = node.variable
        if var.read_only or session.program.type_of(var).is_read_only or \
                node.type.is_read_only:
            raise LiveError(f"{path} is read-only ({var.section or 'const'})")
        kind = Codec.leaf_kind(node.type)
        if kind not in ("int", "float"):
            raise LiveError(f"{path} is a {node.type.spell()}; a step needs an integer or a "
                            "floating-point variable")
        self.node = node
        self.is_int = kind == "int"
        self.base = float(session.read_node(node))
        value = self.base + amplitude
        if self.is_int and value != round(value):
            raise LiveError(f"{path} is an integer ({node.type.spell()}); "
                            f"{self.base:g} {amplitude:+g} is not")
        try:  # the type's own range, exactly as a write would check it
            session.codec.parse(node.type, self._text(value), node.bit_size)
        except ValueInputError as exc:
            raise LiveError(f"{path}: {self.base:g} {amplitude:+g} does not fit: {exc}") from None

    def _text(self, value: float) -> str:
        return str(round(value)) if self.is_int else repr(float(value))

    def set(self, value: float) -> float:
        self.changed = True
        return float(self.session.write_node(self.node, self._text(value)))


def _stepper(spec: StepSpec, target: Any, session: Session | None) -> _Stepper:
    name = spec.variable.strip()
    hello = getattr(target, "hello", None)
    has_params = hello is not None and bool(hello.capabilities & Capability.PARAMETERS)
    if has_params:
        try:
            return _ParamStepper(target, name, spec.amplitude)
        except RemoteError as exc:
            if exc.status != Status.UNKNOWN_PARAM:
                raise  # not a parameter: a C path, perhaps; any other refusal is real
    if session is None:
        raise LiveError(f"no parameter named {name!r}, and without an ELF no variable either")
    try:
        return _VariableStepper(session, name, spec.amplitude)
    except IntrospectError as exc:
        what = "no parameter or variable" if has_params else "no variable"
        raise LiveError(f"{what} named {name!r}: {exc}") from None


# ----- channels -------------------------------------------------------------------------------

def _leaves(session: Session, path: str) -> list[str]:
    try:
        node = session.program.resolve(path)
    except IntrospectError:
        return []
    if node.address is None:
        return []
    if Codec.leaf_kind(node.type) != "other":
        return [node.path]
    return [n.path for n in session.program.leaves(node)]


def default_channels(session: Session, controllers: Sequence[Controller] = (),
                     *, joint_targets: bool = True) -> list[str]:
    """The firmware's gyro rates, each controller's P, I, D and output, and the joint targets,
    those of them that the ELF has (by the naming conventions of ``terms``)."""
    paths = _leaves(session, GYRO_PATH)
    for controller in controllers:
        paths.extend(term_paths(session.program, controller.name).values())
    if joint_targets:
        paths.extend(_leaves(session, JOINT_TARGET_PATH))
    return list(dict.fromkeys(paths))


@dataclass
class _Column:
    path: str
    address: int
    decoder: ChannelDecoder


def _columns(session: Session, paths: Sequence[str]) -> list[_Column]:
    out = []
    for path in dict.fromkeys(paths):
        try:
            node = session.program.resolve(path)
            if node.address is None:
                raise IntrospectError(f"{path} has no fixed address")
            out.append(_Column(path, node.address + session.bias,
                               ChannelDecoder.for_node(node, session.codec)))
        except (IntrospectError, NotPlottable) as exc:
            raise LiveError(f"cannot record {path}: {exc}") from None
    return out


# ----- the clock ------------------------------------------------------------------------------

class _Clock:
    """The firmware's cycle counter (its variable, or STATUS), or the host's clock without one."""

    def __init__(self, target: Any, session: Session | None, period_s: float) -> None:
        self.target = target
        self.period_s = period_s
        self.node: Node | None = None
        self.decoder: ChannelDecoder | None = None
        self.address = 0
        hello = getattr(target, "hello", None)
        self.status = hello is not None and bool(hello.capabilities & Capability.STATUS)
        if session is not None:
            with contextlib.suppress(IntrospectError, NotPlottable):
                node = session.program.resolve(CYCLE_COUNTER_PATH)
                if node.address is not None:
                    self.decoder = ChannelDecoder.for_node(node, session.codec)
                    self.address = node.address + session.bias
                    self.order = session.codec.byte_order
        self._t0 = time.monotonic()

    @property
    def counts_cycles(self) -> bool:
        return self.decoder is not None or self.status

    def cycle(self) -> int | None:
        if self.decoder is not None:
            raw = self.target.read_memory(self.address, self.decoder.length)
            return int(self.decoder.decode_bytes(raw, self.order))
        if self.status:
            return int(self.target.status().cycle_counter)
        return None

    def now_s(self) -> float:
        cycle = self.cycle()
        return cycle * self.period_s if cycle is not None else time.monotonic() - self._t0


# ----- recorders ------------------------------------------------------------------------------

class _Recorder:
    """Collects (time, row) blocks and lets the run wait for a target time."""

    mode = ""

    def __init__(self, columns: list[_Column], cancel: CancelToken | None) -> None:
        self.columns = columns
        self.cancel = cancel
        self.times: list[np.ndarray] = []
        self.blocks: list[np.ndarray] = []
        self.latest_s: float | None = None
        self.lost = 0
        self.note = ""
        self.cond = threading.Condition()

    def _add(self, times: np.ndarray, rows: np.ndarray) -> None:
        with self.cond:
            self.times.append(times)
            self.blocks.append(rows)
            self.latest_s = float(times[-1])
            self.cond.notify_all()

    def wait_until(self, stamp_s: float) -> None:
        """Until a sample at or after ``stamp_s`` has arrived; raises on cancel or a stall."""
        with self.cond:
            last, last_wall = self.latest_s, time.monotonic()
            while self.latest_s is None or self.latest_s < stamp_s - 1e-9:
                if self.cancel is not None:
                    self.cancel.check()
                if self.latest_s != last:
                    last, last_wall = self.latest_s, time.monotonic()
                elif time.monotonic() - last_wall > STALL_S:
                    raise TargetError(f"no {self.mode} samples for {STALL_S:g} s: the target "
                                      "stopped answering")
                self.cond.wait(0.05)

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        with self.cond:
            if not self.times:
                return np.zeros(0), np.zeros((0, len(self.columns)))
            return np.concatenate(self.times), np.concatenate(self.blocks)


class _StreamRecorder(_Recorder):
    mode = "stream"

    def __init__(self, target: Any, session: Session, columns: list[_Column],
                 cancel: CancelToken | None) -> None:
        super().__init__(columns, cancel)
        self.session = session
        # The streamer's own STREAM_INFO says which indices are free (the plots use the low ones).
        self.streamer = Streamer(target)
        limits = self.streamer.limits
        free = [s.index for s in limits.streams if s.state == 0]
        if not free:
            self.streamer.close()
            raise StreamError(Status.TOO_LARGE,
                              f"all {limits.stream_max} streams of the firmware are in use")
        self.index = max(free)
        wants = [Want(c.path, c.address, c.decoder.length) for c in columns]
        try:
            plan = plan_stream(wants, limits.ranges_max, limits.record_max - HEADER.size)
        except ValueError as exc:
            self.streamer.close()
            raise LiveError(f"the channels do not fit one stream: {exc}") from None
        offsets = np.cumsum([0] + [n for _, n in plan.ranges])
        by_path = {p.key: int(offsets[p.index]) + p.offset for p in plan.pieces}
        self.offsets = [by_path[c.path] for c in columns]
        self.handle: StreamHandle | None = None
        try:
            # One sample per record: the run acts on target time, so none may wait for a batch.
            self.handle = self.streamer.configure(self.index, plan.ranges, sink=self._on_block,
                                                  latency_s=0.0)
        except BaseException:
            self.streamer.close()
            raise

    def _on_block(self, handle: StreamHandle, times: np.ndarray, samples: np.ndarray) -> None:
        order = self.session.codec.byte_order
        rows = np.empty((len(times), len(self.columns)))
        for k, (column, offset) in enumerate(zip(self.columns, self.offsets, strict=True)):
            rows[:, k] = column.decoder.decode(samples[:, offset: offset + column.decoder.length],
                                               order)
        self._add(times.copy(), rows)

    def start(self) -> float:
        assert self.handle is not None
        return self.streamer.start([self.handle]) * self.streamer.cycle_period_s

    def stop(self) -> None:
        try:
            if self.handle is not None and self.handle.running:
                self.streamer.stop([self.handle])  # the last partial record comes first
                self.lost = self.handle.stats.lost_samples
        finally:
            with contextlib.suppress(TargetError):
                self.streamer.close()


class _PollRecorder(_Recorder):
    mode = "poll"

    def __init__(self, target: Any, session: Session, columns: list[_Column], clock: _Clock,
                 hz: float, cancel: CancelToken | None) -> None:
        super().__init__(columns, cancel)
        self.target = target
        self.session = session
        self.clock = clock
        self.period = 1.0 / hz
        wants = [Want(c.path, c.address, c.decoder.length) for c in columns]
        if clock.decoder is not None:
            wants.append(Want(("__cycle__",), clock.address, clock.decoder.length))
        self.plan = plan_reads(wants, target.max_payload, target.address_size)
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self.error: BaseException | None = None

    def start(self) -> float:
        now = self.clock.now_s()
        self._thread = threading.Thread(target=self._loop, name="tuning-poll", daemon=True)
        self._thread.start()
        return now

    def _loop(self) -> None:
        order = self.session.codec.byte_order
        last: float | None = None
        next_at = time.monotonic()
        while not self._stop.is_set():
            try:
                data = self.plan.read(self.target)
            except TargetError as exc:
                self.error = exc
                return
            if self.clock.decoder is not None:
                stamp = self.clock.decoder.decode_bytes(data[("__cycle__",)], order) * \
                    self.clock.period_s
            else:
                stamp = time.monotonic() - self.clock._t0
            if stamp != last:  # polled twice within one cycle: the same sample again
                row = [c.decoder.decode_bytes(data[c.path], order) for c in self.columns]
                self._add(np.array([stamp]), np.array([row]))
                last = stamp
            next_at += self.period
            delay = next_at - time.monotonic()
            if delay < 0:
                next_at, delay = time.monotonic(), 0.0
            self._stop.wait(delay)

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5)


# ----- ground truth on the simulated body -----------------------------------------------------

class _TruthSampler:
    """Ground truth once per control cycle from the body's step hook; a push at its cycle."""

    def __init__(self, robot: Any, cycle_us: int) -> None:
        self.robot = robot
        self.cycle_us = cycle_us
        self.rows: dict[int, tuple[float, ...]] = {}
        self.push: PushSpec | None = None
        self.push_cycle: int | None = None
        self.pushed_cycle: int | None = None
        self.start_world_s: float | None = None
        self.fall_time_s: float | None = None
        self._last = -1
        self._previous: Callable[[Any], None] | None = None
        self._installed = False

    def install(self) -> None:
        self._previous = self.robot.after_step
        self.robot.after_step = self._hook
        self._installed = True

    def remove(self) -> None:
        if self._installed and self.robot.after_step == self._hook:
            self.robot.after_step = self._previous
        self._installed = False

    def schedule(self, push: PushSpec, cycle: int) -> None:
        with self.robot._lock:  # against the hook, which runs under the same lock
            self.push, self.push_cycle = push, cycle

    def _hook(self, robot: Any) -> None:
        if self._previous is not None:
            self._previous(robot)
        cycle = robot.library.time_us() // self.cycle_us
        if cycle <= self._last:
            return
        self._last = cycle
        world = robot.world
        if self.start_world_s is None:
            self.start_world_s = float(world.data.time)
        g = world.ground_truth()
        rates = np.degrees(world.data.sensordata[:3])
        self.rows[cycle] = (g.tilt_deg, g.roll_deg, g.pitch_deg,
                            float(rates[0]), float(rates[1]), float(rates[2]))
        fall = world.fall_time_s
        if self.fall_time_s is None and fall is not None and fall >= self.start_world_s:
            self.fall_time_s = float(fall)
        if self.push is not None and self.push_cycle is not None and \
                self.pushed_cycle is None and cycle >= self.push_cycle:
            world.push(self.push.force_n, self.push.direction_deg, self.push.duration_s)
            self.pushed_cycle = cycle

    def wait_pushed(self, recorder: _Recorder, period_s: float) -> None:
        assert self.push_cycle is not None
        recorder.wait_until(self.push_cycle * period_s)
        with recorder.cond:  # the hook runs before the cycle's sample leaves the firmware
            while self.pushed_cycle is None:
                recorder.cond.wait(0.05)
                if recorder.cancel is not None:
                    recorder.cancel.check()


# ----- the run --------------------------------------------------------------------------------

def run_live(spec: Spec, target: Any, session: Session | None, *,
             record: Sequence[str] | None = None, controllers: Sequence[Controller] = (),
             robot: Any = None, gains: Mapping[str, float] | None = None,
             mode: str = "auto", poll_hz: float = DEFAULT_POLL_HZ,
             cancel: CancelToken | None = None, label: str = "") -> Run:
    """Run ``spec`` on the connected ``target``; see the module docstring.

    ``record``: C paths to record (default ``default_channels``); the stepped variable is
    added. ``robot``: the simulated body behind ``sim://`` (``LinkInfo.robot``), needed for a
    push and giving the ground-truth channels. ``gains``: what the run is labelled with
    (default: the controllers' gains read from the target). ``mode``: auto, stream or poll.
    """
    if mode not in ("auto", "stream", "poll"):
        raise ValueError(f"mode must be auto, stream or poll, not {mode!r}")
    if isinstance(spec, PushSpec) and robot is None:
        raise LiveError("a push needs the simulated body (a sim:// target)")
    if session is None:
        raise LiveError("recording needs the firmware's ELF (connect with --elf)")
    hello = getattr(target, "hello", None)
    period_s = hello.cycle_period_us / 1e6 if hello is not None else 0.01
    stepper = _stepper(spec, target, session) if isinstance(spec, StepSpec) else None
    paths = list(default_channels(session, controllers) if record is None else record)
    if isinstance(stepper, _VariableStepper) and stepper.name not in paths:
        paths.insert(0, stepper.name)
    columns = _columns(session, paths)
    if not columns:
        raise LiveError("nothing to record")
    if gains is None:
        gains = _read_gains(target, controllers)
    clock = _Clock(target, session, period_s)
    can_stream = hello is not None and bool(hello.capabilities & Capability.STREAMING)
    if mode == "stream" and not can_stream:
        raise LiveError("this target does not stream; use polling")
    recorder: _StreamRecorder | _PollRecorder
    if mode != "poll" and can_stream:
        try:
            recorder = _StreamRecorder(target, session, columns, cancel)
        except StreamError as exc:
            if mode == "stream":
                raise
            recorder = _PollRecorder(target, session, columns, clock, poll_hz, cancel)
            recorder.note = f"streaming refused ({exc}); polled"
    else:
        recorder = _PollRecorder(target, session, columns, clock, poll_hz, cancel)
    truth = _TruthSampler(robot, round(period_s * 1e6)) if robot is not None else None
    walking = isinstance(spec, PushSpec) and spec.walking
    events: list[tuple[float, float]] = []  # (time, value) of each write, for a parameter
    brackets: list[int] = []
    try:
        if walking:
            assert isinstance(spec, PushSpec)
            target.select_module(MotionModule.WALK)
            target.walk(spec.walk_vx, 0.0, 0.0)
        if truth is not None:
            truth.install()
        start_s = recorder.start()
        if isinstance(spec, PushSpec):
            assert truth is not None
            truth.schedule(spec, round((start_s + spec.at_s) / period_s))
            truth.wait_pushed(recorder, period_s)
            assert truth.pushed_cycle is not None
            event_s = truth.pushed_cycle * period_s
        else:
            assert stepper is not None
            recorder.wait_until(start_s + spec.at_s)
            event_s = _write(stepper, stepper.base + spec.amplitude, clock, events, brackets)
            if spec.duration_s is not None:
                recorder.wait_until(event_s + spec.duration_s)
                _write(stepper, stepper.base, clock, events, brackets)
                stepper.changed = False
        recorder.wait_until(start_s + spec.seconds)
        if isinstance(recorder, _PollRecorder) and recorder.error is not None:
            raise recorder.error
    finally:
        try:
            recorder.stop()  # first: the restore below is not part of the recording
        finally:
            try:
                if stepper is not None:
                    try:
                        stepper.restore()
                    except Exception as exc:  # the user must hear the target kept the change
                        raise TargetError(f"{stepper.name} was NOT restored to "
                                          f"{stepper.base:g}: {exc}") from exc
            finally:
                if truth is not None:
                    truth.remove()
                if walking:
                    with contextlib.suppress(TargetError):
                        target.stop_motion()
    return _assemble(spec, label, dict(gains), recorder, truth, stepper, events, brackets,
                     start_s, start_s + spec.seconds, event_s, period_s, clock)


def _write(stepper: _Stepper, value: float, clock: _Clock, events: list[tuple[float, float]],
           brackets: list[int]) -> float:
    before = clock.cycle()
    stored = stepper.set(value)
    after = clock.cycle()
    if before is None or after is None:
        stamp = clock.now_s()
    else:
        stamp = before * clock.period_s
        brackets.append(after - before)
    events.append((stamp, stored))
    return stamp


def _read_gains(target: Any, controllers: Sequence[Controller]) -> dict[str, float]:
    hello = getattr(target, "hello", None)
    if hello is None or not hello.capabilities & Capability.PARAMETERS:
        return {}
    return {n: float(target.param_get(n)) for c in controllers for n in c.gain_names()}


def _assemble(spec: Spec, label: str, gains: dict[str, float], recorder: _Recorder,
              truth: _TruthSampler | None, stepper: _Stepper | None,
              events: list[tuple[float, float]], brackets: list[int], start_s: float,
              end_s: float, event_s: float, period_s: float, clock: _Clock) -> Run:
    stamps, rows = recorder.result()
    keep = (stamps > start_s + 1e-9) & (stamps <= end_s + 1e-9)
    stamps, rows = stamps[keep], rows[keep]
    order = np.argsort(stamps, kind="stable")
    stamps, rows = stamps[order], rows[order]
    channels = {c.path: rows[:, k] for k, c in enumerate(recorder.columns)}
    if truth is not None:
        cycles = np.rint(stamps / period_s).astype(np.int64)
        data = np.full((len(stamps), len(TRUTH_CHANNELS)), np.nan)
        for k, cycle in enumerate(cycles):
            row = truth.rows.get(int(cycle))
            if row is not None:
                data[k] = row
        channels.update({n: data[:, i] for i, n in enumerate(TRUTH_CHANNELS)})
    if isinstance(stepper, _ParamStepper):
        # A parameter has no address to stream: its channel is the value the firmware stored,
        # from each write's event time on (the host knows exactly what it set and when).
        values = np.full(len(stamps), stepper.base)
        for stamp, value in events:
            values[stamps > stamp + 1e-9] = value
        channels[stepper.name] = values
    fell = truth is not None and truth.fall_time_s is not None
    fall_s = None
    if fell:
        assert truth is not None and truth.start_world_s is not None
        fall_s = truth.fall_time_s - truth.start_world_s  # type: ignore[operator]
    run = Run(label or spec.label, spec, gains, stamps - start_s, channels, event_s - start_s,
              fell, fall_s)
    compute_metrics(run)
    run.summary.update({
        "target_mode": recorder.mode, "samples": len(stamps),
        "lost_samples": int(recorder.lost),
        "timebase": "cycle counter" if recorder.mode == "stream" or clock.counts_cycles
        else "host clock"})
    if truth is None:
        run.summary["fell"] = None  # nothing here can tell
    if brackets:
        run.summary["write_window_cycles"] = max(brackets)
    if stepper is not None:
        run.summary.update({"stepped": stepper.name, "stepped_kind": stepper.kind,
                            "base": stepper.base})
    if recorder.note:
        run.summary["note"] = recorder.note
    if not math.isfinite(run.event_s):
        raise TargetError("the event time was not measured")
    return run
