"""Experiments on a connected target: a step or pulse on a parameter or a variable, or a push.

``run_live(spec, target, session)`` runs a ``StepSpec`` on any live target (the in-process
``sim://``, the POSIX firmware over TCP, a serial board, a ``gdb://`` memory-only target): the
stepped parameter or variable (``steppers``) goes to ``base + amplitude`` at ``at_s`` and, for a
pulse, back after ``duration_s`` from the cycle the first write had surely landed by (the recording
runs on past ``seconds`` when the end came late); it is restored to ``base`` when the run ends, also
on an error or a cancel. Every check happens before the first write, so a refused run changes
nothing. The chosen channels are recorded by ``workbench.acquire.recording.Recording``: on a stream
of their own beside the plots' streams, or polled with the cycle counter in the same READ_MANY when
the target cannot stream. Samples carry the firmware's cycle counter; the write's event time is the
counter read just before the write (the write lands after that cycle, so the first sample that can
show it is the next). A ``PushSpec`` runs on a ``sim://`` target's body, whose ground truth
``truth.TruthSampler`` samples once per control cycle and pushes at exactly its cycle. The ``Run``
gets its metrics from ``compute_metrics``.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from firmware_bridge.api import LinkTarget
from firmware_bridge.errors import TargetError
from firmware_bridge.humanoid import HumanoidMotion, MotionModule, motion_for
from workbench.acquire.channels import Channel, ChannelSpec, NotPlottable, resolve_channels
from workbench.acquire.recording import STALL_S, Recording
from workbench.acquire.session import Session
from workbench.acquire.timebase import TargetClock, cycle_period_s
from workbench.introspect.program import IntrospectError
from workbench.introspect.values import Codec

from .controllers import Controller
from .experiments import PushSpec, Run, Spec, StepSpec, compute_metrics
from .simrun import TRUTH_CHANNELS, Cancelled, CancelToken
from .steppers import LiveError, ParamStepper, Stepper, VariableStepper, make_stepper
from .terms import term_paths
from .truth import TruthSampler

GYRO_PATH = "robot_gyro_rad_s"
JOINT_TARGET_PATH = "robot_joint_target"
DEFAULT_POLL_HZ = 100.0

__all__ = ["STALL_S", "CancelToken", "Cancelled", "LiveError", "default_channels", "run_live"]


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


def _channels(session: Session, paths: Sequence[str]) -> list[Channel]:
    out = []
    for path in dict.fromkeys(paths):
        try:
            out.extend(resolve_channels(session, [ChannelSpec(path)]))
        except (IntrospectError, NotPlottable) as exc:
            raise LiveError(f"cannot record {path}: {exc}") from None
    return out


# ----- the run --------------------------------------------------------------------------------

def run_live(spec: Spec, target: LinkTarget, session: Session | None, *,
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
    period_s = cycle_period_s(target)
    stepper = make_stepper(spec, target, session) if isinstance(spec, StepSpec) else None
    paths = list(default_channels(session, controllers) if record is None else record)
    if isinstance(stepper, VariableStepper) and stepper.name not in paths:
        paths.insert(0, stepper.name)
    channels = _channels(session, paths)
    if not channels:
        raise LiveError("nothing to record")
    if gains is None:
        gains = _read_gains(target, controllers)
    can_stream = target.streams is not None
    if mode == "stream" and not can_stream:
        raise LiveError("this target does not stream; use polling")
    try:
        recorder = Recording(session, channels, mode=mode, poll_hz=poll_hz,
                             check=cancel.check if cancel is not None else None)
    except ValueError as exc:
        raise LiveError(f"the channels do not fit one stream: {exc}") from None
    clock = recorder.clock
    truth = TruthSampler(robot, round(period_s * 1e6)) if robot is not None else None
    walking = isinstance(spec, PushSpec) and spec.walking
    motion = _motion(target) if walking else None
    events: list[tuple[float, float]] = []  # (time, value) of each write, for a parameter
    brackets: list[int] = []
    try:
        if walking:
            assert isinstance(spec, PushSpec)
            assert motion is not None
            motion.select(MotionModule.WALK)
            motion.walk(spec.walk_vx, 0.0, 0.0)
        if truth is not None:
            truth.install()
        start_s = recorder.start()
        end_s = start_s + spec.seconds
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
                # Held from the counter read after the write, when it had surely landed: a
                # slow round trip stretches the pulse, never shortens it.
                landed_s = event_s + (brackets[-1] * period_s if brackets else 0.0)
                recorder.wait_until(landed_s + spec.duration_s)
                back_s = _write(stepper, stepper.base, clock, events, brackets)
                stepper.changed = False
                # A late end (a loaded host) is still recorded: the run goes on to the cycle
                # after the end write had surely landed.
                end_s = max(end_s, back_s + ((brackets[-1] if brackets else 0) + 1) * period_s)
        recorder.wait_until(end_s)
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
                if motion is not None:
                    with contextlib.suppress(TargetError):
                        motion.stop()
    return _assemble(spec, label, dict(gains), recorder, truth, stepper, events, brackets,
                     start_s, end_s, event_s, period_s, clock)


def _write(stepper: Stepper, value: float, clock: TargetClock, events: list[tuple[float, float]],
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


def _read_gains(target: LinkTarget, controllers: Sequence[Controller]) -> dict[str, float]:
    if target.params is None:
        return {}
    return {n: float(target.params.get(n)) for c in controllers for n in c.gain_names()}


def _assemble(spec: Spec, label: str, gains: dict[str, float], recorder: Recording,
              truth: TruthSampler | None, stepper: Stepper | None,
              events: list[tuple[float, float]], brackets: list[int], start_s: float,
              end_s: float, event_s: float, period_s: float, clock: TargetClock) -> Run:
    stamps, rows = recorder.result()
    keep = (stamps > start_s + 1e-9) & (stamps <= end_s + 1e-9)
    stamps, rows = stamps[keep], rows[keep]
    order = np.argsort(stamps, kind="stable")
    stamps, rows = stamps[order], rows[order]
    channels = {c.path: rows[:, k] for k, c in enumerate(recorder.channels)}
    if truth is not None:
        cycles = np.rint(stamps / period_s).astype(np.int64)
        data = np.full((len(stamps), len(TRUTH_CHANNELS)), np.nan)
        for k, cycle in enumerate(cycles):
            row = truth.rows.get(int(cycle))
            if row is not None:
                data[k] = row
        channels.update({n: data[:, i] for i, n in enumerate(TRUTH_CHANNELS)})
    if isinstance(stepper, ParamStepper):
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
        "target_mode": recorder.mode, "samples": len(stamps), "start_s": start_s,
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


def _motion(target: LinkTarget) -> HumanoidMotion:
    motion = motion_for(target)
    if motion is None:
        raise LiveError("a walking push needs a firmware that takes motion commands")
    return motion
