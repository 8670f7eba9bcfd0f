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

The status polls, which are most of the bus traffic, do not come back to Python one by one:
after every physics step (and after any packet Python handled) the body's standing answers to
them (:mod:`~firmware_bridge.simbody.polling`, the same bytes and timing the emulated servos
would produce) are left with the library, which answers matching requests itself; the polls
so answered are booked back into the emulators before Python handles the next packet and at
the end of every ``advance_us``. ``canned_replies=False`` (or a library without the call)
keeps the callback for every packet, the reference the fast path must equal.

Disturbances (``push``, ``reset_standing``, ``lay``) and ``ground_truth`` may be called from
any thread; a lock serialises them with the stepping.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable

import numpy as np

from ..simbody import GroundTruth, World
from ..simbody.polling import REQUEST_LEN, PollAnswers
from .library import ADC_CHANNELS, ADC_QUEUE, SimLibrary


class SimRobotError(RuntimeError):
    """The body failed while the firmware was talking to it."""


class SimRobot:
    """Firmware library + body, advanced together; thread-safe."""

    def __init__(self, library: SimLibrary, *, seed: int = 0,
                 canned_replies: bool = True, library_values: bool = True) -> None:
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
        self._polls = (PollAnswers(self.world)
                       if canned_replies and library.has_canned_replies else None)
        # The library computes the replies' values itself from the body's arrays where it
        # can; otherwise they are filled with numpy after every step.
        self._live = self._polls is not None and library_values and library.has_live_servos
        self._tails_at = self._hits_at = 0  # addresses of the polls' buffers
        self._present_at = 0
        # The ADC samples of a step go to the library from here (a fixed address).
        self._adc_buffer = np.zeros((ADC_QUEUE, ADC_CHANNELS), dtype=np.uint16)
        self._adc_buffer_at = self._adc_buffer.ctypes.data
        # The library computes the samples itself from the IMU's truth and noise, if it can.
        self._adc_in_library = library_values and library.has_adc_model
        self._truth_at = self.world.imu_truth.ctypes.data
        self._scale_at = self.world.imu.scale.ctypes.data
        self._addresses: dict[int, tuple[np.ndarray, int]] = {}
        library.set_bus_handler(self._on_bus_packet)

    # --- time -------------------------------------------------------------------------

    def time_us(self) -> int:
        """Firmware (virtual) time; the body is up to one physics step ahead."""
        return self.library.time_us()

    def advance_us(self, us: int) -> None:
        """Advance firmware and body by ``us`` microseconds of simulated time."""
        with self._lock:
            library, polls = self.library, self._polls
            now = library.time_us()
            target = now + us
            if polls is not None and polls.stale():  # tables changed since the last call
                self._rebuild_answers()
            while True:
                if self._physics_us < target:
                    self._physics_step()
                step_end = min(target, self._physics_us)
                if polls is not None and not self._live:
                    self._leave_tails()
                library.advance_us(step_end - now)
                now = step_end
                self._raise_failure()
                if self.after_step is not None:
                    self.after_step(self)
                    if polls is not None and polls.stale():
                        self._rebuild_answers()
                if step_end >= target:
                    break
            if polls is not None:
                self._book_answers()

    def _physics_step(self) -> None:
        world = self.world
        first_s = world.imu.next_sample_time_s
        world.step()
        self._physics_us += self.step_us
        if self._adc_in_library:
            noise = world.take_adc_noise()
            if noise is not None:
                self._feed_sensed(first_s, *noise)
                return
        samples = world.take_adc_samples(self._adc_buffer)
        if len(samples):
            first_us = round(first_s * 1e6)
            if samples.base is self._adc_buffer:
                accepted = self.library.adc_feed_from(self._adc_buffer_at, len(samples),
                                                      first_us, self._adc_period_us)
            else:
                accepted = self.library.adc_feed(samples, first_us, self._adc_period_us)
            if accepted != len(samples):
                raise SimRobotError(f"firmware ADC queue full ({accepted}/{len(samples)})")

    def _feed_sensed(self, first_s: float, count: int, drift: np.ndarray, drift_row: int,
                     noise: np.ndarray, noise_row: int) -> None:
        """The step's ADC samples computed by the library from the IMU's truth and noise."""
        if not count:
            return
        imu = self.world.imu
        offset = imu.zero_bias
        accepted = self.library.adc_feed_sensed(
            self._truth_at, self._address(offset), self._scale_at,
            self._address(drift) + drift_row * 48, self._address(noise) + noise_row * 48,
            count, round(first_s * 1e6), self._adc_period_us)
        if accepted != count:
            raise SimRobotError(f"firmware ADC queue full ({accepted}/{count})")

    def _address(self, array: np.ndarray) -> int:
        """Where a (contiguous, owned) array's data lives; looked up once per array."""
        known = self._addresses.get(id(array))
        if known is None or known[0] is not array:
            if len(self._addresses) > 8:
                self._addresses.clear()  # the arrays of blocks gone by
            known = self._addresses[id(array)] = (array, array.ctypes.data)
        return known[1]

    def _on_bus_packet(self, bus: int, data: bytes, end_us: int) -> None:
        # Called from C: an exception here would be printed and lost, so keep it for later.
        try:
            self.bus_packets[bus] += 1
            for reply in self.world.buses[bus].transmit(data, float(end_us)):
                if not self.library.bus_reply(bus, reply.data, math.ceil(reply.start_us)):
                    raise SimRobotError(f"bus {bus}: firmware refused a reply")
            if self._polls is not None and self._polls.stale():
                self._rebuild_answers()  # the packet changed what the servos answer
        except BaseException as exc:
            if self._failure is None:
                self._failure = exc

    def _rebuild_answers(self) -> None:
        """New standing answers after a change of the tables: book the old ones' use, give
        the library the new records and this step's tails."""
        polls = self._polls
        assert polls is not None
        self._book_answers()
        polls.rebuild()
        self._tails_at = polls.tails.ctypes.data
        self._hits_at = polls.hits.ctypes.data
        given = {r.bus: r for r in polls.buses}
        for bus in range(len(self.world.buses)):
            r = given.get(bus)
            if r is None:
                self.library.bus_canned(bus, b"", 0, REQUEST_LEN, 0, (), None)
            else:
                self.library.bus_canned(bus, r.records, r.count, REQUEST_LEN, r.reply_len,
                                        r.delays_us, None)
        if not self._live:
            self._leave_tails()
            return
        arrays, _, _ = self.world.present_sources()
        sources = [a.ctypes.data for a in arrays]
        index, coefficients = polls.live_index.ctypes.data, polls.live_coefficients.ctypes.data
        overload = polls.live_overload_at.ctypes.data
        self._present_at = polls.last_present.ctypes.data
        first, length = polls.polled_range
        for r in polls.buses:
            self.library.bus_canned_servos(r.bus, sources, index + r.start * 12,
                                           coefficients + r.start * 32, overload + r.start * 2,
                                           first, length)

    def _leave_tails(self) -> None:
        """Give the library this step's reply tails (present values, error bits, checksums),
        taking the use of the last ones."""
        polls = self._polls
        assert polls is not None
        if polls.fill():
            tail_len = polls.tails.shape[1]
            for r in polls.buses:
                self.library.bus_canned_tails(r.bus, self._tails_at + r.start * tail_len,
                                              tail_len, self._hits_at + r.start * 4)
            polls.note_hits(filled_sent=True)

    def _book_answers(self) -> None:
        """Book the polls the library answered so far into the emulators."""
        polls = self._polls
        assert polls is not None
        for r in polls.buses:
            self.library.bus_canned_tails(r.bus, None, 0, self._hits_at + r.start * 4)
            if self._live:
                self.library.bus_canned_present(r.bus, self._present_at + r.start * 6)
        if self._live:
            polls.note_live_hits()
        else:
            polls.note_hits(filled_sent=False)
        for bus, count in polls.book().items():
            self.bus_packets[bus] += count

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
        with self._lock:
            if self._polls is not None:
                self._book_answers()
                self._polls = None
            self.library.set_bus_handler(None)
