"""The simulated robot: the firmware library coupled to the MuJoCo body, in lockstep.

:class:`SimRobot` owns a :class:`~firmware_bridge.simbody.World` and drives one claimed
:class:`~.library.SimLibrary`. Time advances in physics steps (2 ms): each step first runs the
physics, then queues the ADC samples the IMU took during it, then advances the firmware to the
end of the step. While the firmware advances, every packet its bus master finishes sending is
handed (through the library's bus handler, a ctypes callback) to the emulated servos of that
bus, which answer at once with timed status packets; so a query and its reply fit inside the
cycle exactly as the bytes and return delays allow. Goal positions written during a step act
from the next one; present positions read during a step are those at its end (the body is at
most one step ahead of the firmware). Nothing else crosses: the firmware sees bus bytes and ADC
counts only, and ground truth comes from the simulator. Given a seed, every run is the same.

Disturbances (``push``, ``reset_standing``, ``lay``) and ``ground_truth`` may be called from
any thread; a lock serialises them with the stepping.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable

import numpy as np

from ..simbody import GroundTruth, World
from .library import SimLibrary


class SimRobotError(RuntimeError):
    """The body failed while the firmware was talking to it."""


class SimRobot:
    """Firmware library + body, advanced together; thread-safe."""

    def __init__(self, library: SimLibrary, *, seed: int = 0) -> None:
        self.library = library
        self.seed = seed
        self.world = World(seed=seed)
        self.step_us = round(self.world.timestep * 1e6)
        self._lock = threading.RLock()
        self._physics_us = 0
        self._failure: BaseException | None = None
        self._adc_period_us = round(self.world.imu.period_s * 1e6)
        self.bus_packets = [0] * len(self.world.buses)
        self.after_step: Callable[[SimRobot], None] | None = None
        library.set_bus_handler(self._on_bus_packet)

    # --- time -------------------------------------------------------------------------

    def time_us(self) -> int:
        """Firmware (virtual) time; the body is up to one physics step ahead."""
        return self.library.time_us()

    def advance_us(self, us: int) -> None:
        """Advance firmware and body by ``us`` microseconds of simulated time."""
        with self._lock:
            target = self.library.time_us() + us
            while True:
                if self._physics_us < target:
                    self._physics_step()
                step_end = min(target, self._physics_us)
                self.library.advance_us(step_end - self.library.time_us())
                self._raise_failure()
                if self.after_step is not None:
                    self.after_step(self)
                if step_end >= target:
                    return

    def _physics_step(self) -> None:
        world = self.world
        first_s = world.imu.next_sample_time_s
        world.step()
        self._physics_us += self.step_us
        samples = world.take_adc_samples()
        if len(samples):
            accepted = self.library.adc_feed(samples, round(first_s * 1e6), self._adc_period_us)
            if accepted != len(samples):
                raise SimRobotError(f"firmware ADC queue full ({accepted}/{len(samples)})")

    def _on_bus_packet(self, bus: int, data: bytes, end_us: int) -> None:
        # Called from C: an exception here would be printed and lost, so keep it for later.
        try:
            self.bus_packets[bus] += 1
            for reply in self.world.buses[bus].transmit(data, float(end_us)):
                if not self.library.bus_reply(bus, reply.data, math.ceil(reply.start_us)):
                    raise SimRobotError(f"bus {bus}: firmware refused a reply")
        except BaseException as exc:
            if self._failure is None:
                self._failure = exc

    def _raise_failure(self) -> None:
        if self._failure is not None:
            failure, self._failure = self._failure, None
            raise SimRobotError(f"simulated body failed: {failure}") from failure

    # --- disturbances and ground truth (any thread) ------------------------------------

    def push(self, force_n: float, direction_deg: float = 0.0, duration_s: float = 0.1,
             elevation_deg: float = 0.0, rise_s: float = 0.0) -> None:
        """Push the torso (see :meth:`World.push`)."""
        with self._lock:
            self.world.push(force_n, direction_deg, duration_s, elevation_deg, rise_s)

    def reset_standing(self) -> None:
        with self._lock:
            self.world.reset_standing()

    def lay(self, on: str) -> None:
        """Place the robot lying on its ``"front"`` or ``"back"``."""
        with self._lock:
            self.world.lay(on)

    def ground_truth(self) -> GroundTruth:
        with self._lock:
            return self.world.ground_truth()

    def geom_poses(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(time s, world positions (ngeom, 3), rotation matrices (ngeom, 9)) of every geom,
        copied in one consistent snapshot, for pictures of the body."""
        with self._lock:
            data = self.world.data
            return float(data.time), data.geom_xpos.copy(), data.geom_xmat.copy()

    def joint_angles(self) -> list[float]:
        """True joint angles (rad) in ``simbody.JOINTS`` order."""
        with self._lock:
            return [float(a) for a in self.world.joint_angles()]

    def close(self) -> None:
        """Detach from the library (the buses fall silent)."""
        self.library.set_bus_handler(None)
