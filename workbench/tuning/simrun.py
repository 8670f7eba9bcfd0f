"""Headless runs on a fresh simulated robot, faster than real time and the same for a seed.

Each run claims the process's simulated robot (``SimLibrary``), starts the firmware from its
defaults (no parameter file), varies the body if asked (``BodyVariation``, before the first
step), writes the gains under test through ``DirectLink`` at time 0, optionally starts
walking, then advances body and firmware in 10 ms control cycles, applying the push or step
at its exact cycle. Every cycle it records the ground truth (tilt, roll, pitch), the true
body rates and, when asked, firmware variables by C path (the controllers' terms, joint
targets), read by one protocol request per cycle at the cycle's end. There is no stream here
because nothing runs concurrently: a read at each cycle boundary is the sample a stream with
divider 1 would take. ``CancelToken`` stops a run between cycles.
"""

from __future__ import annotations

import threading
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

from firmware_bridge.humanoid import MotionCommand, MotionModule, encode_select, encode_walk
from firmware_bridge.native import SIM_LIBRARY, native_path
from firmware_bridge.params import ParamInfo, encode_param_id
from firmware_bridge.protocol import Command
from firmware_bridge.sim.direct import DirectLink
from firmware_bridge.sim.headless import headless_robot
from firmware_bridge.sim.library import SimLibrary
from firmware_bridge.sim.robot import SimRobot
from firmware_bridge.simbody import variations
from firmware_bridge.simbody.variations import BodyVariation
from workbench.acquire.channels import ChannelDecoder
from workbench.acquire.session import load_bias
from workbench.introspect.program import Program
from workbench.introspect.values import Codec

from .experiments import Run, Spec, StepSpec, compute_metrics

CYCLE_US = 10_000
TRUTH_CHANNELS = ("truth.tilt_deg", "truth.roll_deg", "truth.pitch_deg",
                  "gyro.roll_dps", "gyro.pitch_dps", "gyro.yaw_dps")


class Cancelled(Exception):
    """A run or a search was stopped by its ``CancelToken``."""


class CancelToken:
    def __init__(self) -> None:
        self._event = threading.Event()

    def cancel(self) -> None:
        self._event.set()

    @property
    def cancelled(self) -> bool:
        return self._event.is_set()

    def check(self) -> None:
        if self._event.is_set():
            raise Cancelled("cancelled")


class _Reader:
    """Reads firmware variables by C path once per cycle, in as few requests as fit."""

    def __init__(self, program: Program, link: DirectLink, paths: Sequence[str]) -> None:
        bias = load_bias(program, link.hello)
        codec = Codec("little")
        self.link = link
        self.columns = []
        for path in paths:
            node = program.resolve(path)
            if node.address is None:
                raise ValueError(f"{path} has no fixed address")
            self.columns.append((path, node.address + bias, ChannelDecoder.for_node(node, codec)))
        limit = max(16, link.hello.max_payload - 16)
        self.spans: list[tuple[int, int, list[tuple[str, int, ChannelDecoder]]]] = []
        for path, address, decoder in sorted(self.columns, key=lambda c: c[1]):
            end = address + decoder.length
            if self.spans and end - self.spans[-1][0] <= limit:
                start, _, members = self.spans[-1]
                self.spans[-1] = (start, max(end, self.spans[-1][1]), members)
                members.append((path, address, decoder))
            else:
                self.spans.append((address, end, [(path, address, decoder)]))

    def read(self) -> dict[str, float]:
        out = {}
        for start, end, members in self.spans:
            data = np.frombuffer(self.link.read_memory(start, end - start), dtype=np.uint8)
            for path, address, decoder in members:
                raw = data[address - start: address - start + decoder.length][None, :]
                out[path] = float(decoder.decode(raw)[0])
        return out


def run(spec: Spec, gains: Mapping[str, float] | None = None, *, seed: int = 0,
        record: Sequence[str] = (), library_path: Path | None = None,
        cancel: CancelToken | None = None, label: str = "", truth: bool = True,
        body: BodyVariation | None = None) -> Run:
    """One experiment on a fresh simulated robot (varied as ``body`` says, if given); the
    ``Run`` has its metrics computed."""
    with headless_robot(library_path, seed) as (robot, link):
        if body is not None:
            variations.apply(robot.world, body)
        applied = {}
        for name, value in (gains or {}).items():
            applied[name] = float(link.param_set(name, float(value)))
        reader = _Reader(Program.load(robot.library.path), link, record) if record else None
        result = _cycles(spec, robot, link, reader, cancel, truth)
    t, channels, event_s, fall = result
    out = Run(label or spec.label, spec, applied, t, channels, event_s,
              fall is not None, fall)
    compute_metrics(out)
    return out


def _cycles(spec: Spec, robot: SimRobot, link: DirectLink, reader: _Reader | None,
            cancel: CancelToken | None, truth: bool
            ) -> tuple[np.ndarray, dict[str, np.ndarray], float, float | None]:
    cycles = round(spec.seconds * 1e6 / CYCLE_US)
    event_cycle = round(spec.at_s * 1e6 / CYCLE_US)
    pulse_end = None
    if isinstance(spec, StepSpec):
        base = float(link.param_get(spec.variable))
        if spec.duration_s is not None:
            pulse_end = event_cycle + max(1, round(spec.duration_s * 1e6 / CYCLE_US))
    elif spec.walking:
        link.request(MotionCommand.SELECT, encode_select(MotionModule.WALK))
        link.request(MotionCommand.WALK, encode_walk(spec.walk_vx, 0.0, 0.0))
    names = list(TRUTH_CHANNELS if truth else ("truth.tilt_deg",))
    if reader is not None:
        names += [c[0] for c in reader.columns]
    if isinstance(spec, StepSpec) and spec.variable not in names:
        names.append(spec.variable)
    data = np.full((cycles, len(names)), np.nan)
    world = robot.world
    fall: float | None = None
    for cycle in range(cycles):
        if cancel is not None and cycle % 10 == 0:
            cancel.check()
        if cycle == event_cycle:
            if isinstance(spec, StepSpec):
                link.param_set(spec.variable, base + spec.amplitude)
            else:
                robot.push(spec.force_n, spec.direction_deg, spec.duration_s)
        if pulse_end is not None and cycle == pulse_end:
            assert isinstance(spec, StepSpec)
            link.param_set(spec.variable, base)
        robot.advance_us(CYCLE_US)
        row = data[cycle]
        if truth:
            g = world.ground_truth()
            rates = np.degrees(world.data.sensordata[:3])
            row[:6] = (g.tilt_deg, g.roll_deg, g.pitch_deg, rates[0], rates[1], rates[2])
        else:
            row[0] = world.tilt_deg
        if reader is not None:
            for name, value in reader.read().items():
                row[names.index(name)] = value
        if isinstance(spec, StepSpec):
            row[names.index(spec.variable)] = float(link.param_get(spec.variable))
        if fall is None and world.fall_time_s is not None:
            fall = float(world.fall_time_s)
    t = (np.arange(cycles) + 1) * CYCLE_US / 1e6
    event_s = event_cycle * CYCLE_US / 1e6
    return t, {n: data[:, i] for i, n in enumerate(names)}, event_s, fall


def default_gains(names: Sequence[str], library_path: Path | None = None) -> dict[str, float]:
    """The firmware's registered defaults of ``names`` (from a fresh start)."""
    path = library_path if library_path is not None else native_path(SIM_LIBRARY)
    library = SimLibrary.claim(path)
    try:
        library.init(None)
        link = DirectLink(library)
        return {n: float(link.param_info(n).default) for n in names}
    finally:
        library.release()


def parameter_infos(library_path: Path | None = None) -> list[ParamInfo]:
    """The simulated firmware's parameter registry (for controller discovery)."""
    path = library_path if library_path is not None else native_path(SIM_LIBRARY)
    library = SimLibrary.claim(path)
    try:
        library.init(None)
        link = DirectLink(library)
        count = int.from_bytes(link.request(Command.PARAM_COUNT), "little")
        return [ParamInfo.decode(link.request(Command.PARAM_INFO, encode_param_id(i)))
                for i in range(count)]
    finally:
        library.release()
