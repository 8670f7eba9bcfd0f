"""Ground truth of the simulated body for a live experiment, and a push at an exact cycle.

``TruthSampler`` hooks the body's physics step (``after_step`` of a ``SimRobot`` or a
``HilRobot``, on the simulation's own thread) and samples the ground truth once per control
cycle, stamped with that cycle (``firmware time // cycle period``, the counter a stream stamps
with), so its rows join the recorded samples by cycle. A scheduled push is applied in the hook
at exactly its cycle. The hook it replaced is called first and put back by ``remove``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from workbench.acquire.recording import Recording

from .experiments import PushSpec


class TruthSampler:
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
        cycle = robot.time_us() // self.cycle_us  # the firmware's clock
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

    def wait_pushed(self, recording: Recording, period_s: float) -> None:
        assert self.push_cycle is not None
        recording.wait_until(self.push_cycle * period_s)
        # The hook runs before the cycle's sample leaves the firmware: at most a moment more.
        recording.wait_for(lambda: self.pushed_cycle is not None)
