"""The Cortex-M build driving the MuJoCo body in lockstep: :class:`HilRobot`.

It offers what :class:`~firmware_bridge.sim.robot.SimRobot` offers a scenario (``world``,
``advance_us``, ``push``, ``reset_standing``, ``lay``, ``ground_truth``), with the firmware
running on the emulated board (:class:`~.board.LockstepBoard`) instead of in-process. Every
stop of the board is served before it resumes:

- cycle (SysTick): a 10 ms boundary; ``advance_us`` counts these, so the scenario's grid is
  the board's own.
- ADC (the sample queue ran dry): one physics step of the body, whose IMU samples (the
  sim:// sensor model: counts, bias, noise, drift, at 4 kHz) go into the queue the ADC
  interrupt reads, so the body is at most one step ahead of the firmware, as on sim://.
- bus (a servo line released after a packet): the packet's bytes, which left through the
  servo UART to a TCP listener here, go to that bus's emulated servos at the board time of
  the release; their status packet is staged with the board time at which its last byte is
  off the wire (return delay plus 10 us per byte), when the board's dual timer hands it in.

Since each answer is given while the guest's clock stands still, a run depends on the seed
and the image only. Goal positions written during a step act from the next one; present
positions answered during a step are those at its end.
"""

from __future__ import annotations

import socket
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path

import numpy as np

from ..errors import LinkError
from ..simbody import GroundTruth, World
from . import layout
from .board import DEFAULT_SHIFT, Halt, LockstepBoard

ACCEPT_TIMEOUT_S = 20.0
PACKET_WAIT_S = 5.0
CYCLE_US = 10_000


class HilError(RuntimeError):
    """The lockstep run failed (board, body or the link between them)."""


class _ServoLine:
    """The host end of one servo UART: QEMU connects to it as a client."""

    def __init__(self) -> None:
        self.server = socket.create_server(("127.0.0.1", 0))
        self.peer: socket.socket | None = None
        self.pending = bytearray()

    @property
    def chardev(self) -> str:
        return f"tcp:127.0.0.1:{self.server.getsockname()[1]},nodelay=on"

    def accept(self) -> None:
        self.server.settimeout(ACCEPT_TIMEOUT_S)
        try:
            self.peer, _ = self.server.accept()
        except OSError as exc:
            raise HilError(f"the board's servo UART did not connect: {exc}") from exc
        self.peer.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)

    def take_packet(self) -> bytes:
        """The packet the firmware just finished sending (complete Dynamixel frames)."""
        assert self.peer is not None
        deadline = time.monotonic() + PACKET_WAIT_S
        self.peer.setblocking(False)
        while True:
            try:
                chunk = self.peer.recv(4096)
                if not chunk:
                    raise HilError("the board closed a servo UART")
                self.pending += chunk
                continue
            except BlockingIOError:
                pass
            if _complete(self.pending):
                data = bytes(self.pending)
                self.pending.clear()
                return data
            if time.monotonic() > deadline:
                raise HilError(f"incomplete servo packet from the board: {bytes(self.pending)!r}")
            time.sleep(0.0001)

    def close(self) -> None:
        for s in (self.peer, self.server):
            if s is not None:
                s.close()


def _complete(data: bytearray) -> bool:
    """True when ``data`` is one or more whole Dynamixel 1.0 packets."""
    i = 0
    while i < len(data):
        if len(data) < i + 4 or data[i] != 0xFF or data[i + 1] != 0xFF:
            return False
        i += data[i + 3] + 4
    return i == len(data) and i > 0


class HilRobot:
    """The board + body pair; single-threaded stepping, disturbances from any thread."""

    def __init__(self, elf: Path, *, seed: int = 0, shift: int = DEFAULT_SHIFT) -> None:
        self.elf = Path(elf)
        self.seed = seed
        self.world = World(seed=seed)
        self.step_us = round(self.world.timestep * 1e6)
        self._lock = threading.RLock()
        self._lines = [_ServoLine() for _ in range(layout.BUSES)]
        self.board = LockstepBoard(self.elf, servo_chardevs=[ln.chardev for ln in self._lines],
                                   shift=shift)
        self.cycles = 0
        self.bus_packets = [0] * layout.BUSES
        self.pc_output = bytearray()
        self._pc_pending = 0
        self._rx_busy_until = [0.0] * layout.BUSES
        self._target_cycles = 0
        self._adc_period_us = self.world.imu.period_s * 1e6
        self._adc_rows = round(self.step_us / self._adc_period_us)  # samples per refill
        self._origin_us: float | None = None  # board time of physics time 0
        self._last_adc_us: float | None = None
        self._held: list[np.ndarray] = [np.full(6, 512, dtype=np.uint16)]
        self._held_times: list[float] = [0.0]
        self.adc_ticks_missed = 0
        #: Called with this robot after each physics step, on the stepping thread and under
        #: its lock (as ``SimRobot.after_step``: ground truth per cycle, a push at a cycle).
        self.after_step: Callable[[HilRobot], None] | None = None
        try:
            for line in self._lines:
                line.accept()
            halt = self.board.resume()
            if halt.reason != layout.HALT_BOOT:
                raise HilError(f"the board's first stop was {halt}, not its boot")
            magic = int.from_bytes(self.board.read_block(layout.OFF_MAGIC, 4), "little")
            if magic != layout.MAGIC:
                raise HilError(f"cm_hil's magic is {magic:#x}, not {layout.MAGIC:#x}")
            self.board.write_block(layout.OFF_ENABLED, (1).to_bytes(4, "little"))
            # Physics starts with the first sample the ADC asks for; time 0 of the scenario
            # is the first cycle boundary after that.
            while True:
                halt = self._next()
                if halt.reason == layout.HALT_ADC:
                    break
            while self._next().reason != layout.HALT_CYCLE:
                pass
            self._target_cycles = self.cycles
        except BaseException:
            self.close()
            raise

    # --- time -------------------------------------------------------------------------

    def time_us(self) -> int:
        """Board time since its timer started (us); the servos' clock."""
        return round(self.board.board_us)

    def advance_us(self, us: int) -> None:
        """Run board and body on to the cycle boundary ``us`` after the last one asked for."""
        self._target_cycles += max(1, round(us / CYCLE_US)) if us > 0 else 0
        while self.cycles < self._target_cycles:
            self._next()

    def _next(self) -> Halt:
        """Resume the board to its next stop and serve it."""
        halt = self.board.resume()
        with self._lock:
            if halt.reason == layout.HALT_CYCLE:
                self.cycles += 1
            elif halt.reason == layout.HALT_ADC:
                self._physics_step()
            elif halt.reason == layout.HALT_BUS:
                self._bus_packet(halt.arg)
            self.pc_output += self.board.pc_take()
            self._pc_pending = 0  # the board takes staged PC bytes as it resumes
        return halt

    def run_once(self) -> Halt:
        """One stop further (for links waiting on a reply)."""
        return self._next()

    def _physics_step(self) -> None:
        """The ADC found no sample: step the body up to one step past the board's time and
        queue the next step's worth of samples, the newest one taken by each tick's time (a
        real ADC samples the sensor's present output), so the body follows the board's clock
        even when the firmware loses ADC ticks (counted in ``adc_ticks_missed``)."""
        world = self.world
        now_us = self.board.board_us
        if self._origin_us is None:
            self._origin_us = now_us
        elif self._last_adc_us is not None:
            ticks = round((now_us - self._last_adc_us) / self._adc_period_us)
            # Net of late ticks: one taken late shortens the next interval as much.
            self.adc_ticks_missed += ticks - self._adc_rows
        self._last_adc_us = now_us
        body_us = now_us - self._origin_us
        times: list[float] = []
        rows: list[np.ndarray] = []
        while world.data.time * 1e6 < body_us + self.step_us - 1e-3:
            first_s = world.imu.next_sample_time_s
            world.step()
            if self.after_step is not None:
                self.after_step(self)
            samples = world.take_adc_samples()
            times += [(first_s + i * world.imu.period_s) * 1e6 for i in range(len(samples))]
            rows += list(samples)
        if rows:
            self._held = rows
            self._held_times = times
        picked = []
        for i in range(self._adc_rows):
            tick_us = body_us + i * self._adc_period_us
            k = int(np.searchsorted(self._held_times, tick_us + 1e-3, side="right")) - 1
            picked.append(tuple(int(v) for v in self._held[max(0, k)]))
        self.board.write_block(layout.OFF_ADC_HEAD, layout.adc_block(picked, self._pc_pending))

    def _bus_packet(self, bus: int) -> None:
        if not 0 <= bus < layout.BUSES:
            raise HilError(f"the board reported bus {bus}")
        data = self._lines[bus].take_packet()
        self.bus_packets[bus] += 1
        now_us = self.time_us()
        replies = self.world.buses[bus].transmit(data, float(now_us))
        if not replies:
            return
        payload = b"".join(r.data for r in replies)
        if self._rx_busy_until[bus] > now_us:
            # The last reply has not arrived yet (a late servo): the board would lose it.
            raise HilError(f"bus {bus}: a reply staged while the last one still arrives")
        due_us = replies[-1].end_us
        self._rx_busy_until[bus] = due_us
        self.board.write_block(layout.rx_offset(bus),
                               layout.rx_block(self.board.raw_at_us(due_us), payload))

    # --- the PC link -------------------------------------------------------------------

    def pc_send(self, data: bytes) -> None:
        """Stage bytes for the PC UART's receive ring; the board takes them as it resumes."""
        with self._lock:
            if self._pc_pending + len(data) > layout.PC_SIZE:
                raise HilError(f"{len(data)} PC bytes do not fit the board's inbox")
            self.board.write_block(layout.OFF_PC + self._pc_pending, data)
            self._pc_pending += len(data)
            self.board.write_block(layout.OFF_PC_LEN, self._pc_pending.to_bytes(4, "little"))

    def pc_take(self) -> bytes:
        with self._lock:
            out = bytes(self.pc_output)
            self.pc_output.clear()
            return out

    def read_memory(self, address: int, length: int) -> bytes:
        with self._lock:
            return self.board.read(address, length)

    # --- disturbances and ground truth ---------------------------------------------------

    def push(self, force_n: float, direction_deg: float = 0.0, duration_s: float = 0.1,
             elevation_deg: float = 0.0, rise_s: float = 0.0) -> None:
        with self._lock:
            self.world.push(force_n, direction_deg, duration_s, elevation_deg, rise_s)

    def reset_standing(self) -> None:
        with self._lock:
            self.world.reset_standing()

    def lay(self, on: str) -> None:
        with self._lock:
            self.world.lay(on)

    def ground_truth(self) -> GroundTruth:
        with self._lock:
            return self.world.ground_truth()

    def geom_poses(self) -> tuple[float, np.ndarray, np.ndarray]:
        with self._lock:
            data = self.world.data
            return float(data.time), data.geom_xpos.copy(), data.geom_xmat.copy()

    def joint_angles(self) -> list[float]:
        with self._lock:
            return [float(a) for a in self.world.joint_angles()]

    def board_figures(self) -> dict[str, object]:
        """What the run cost: stops, board time, the instruction-time shift."""
        return {"platform": "cortex-m", "icount_shift": self.board.shift,
                "board_halts": self.board.halts,
                "adc_ticks_missed": self.adc_ticks_missed,
                "bus_packets": list(self.bus_packets)}

    def close(self) -> None:
        if hasattr(self, "board"):
            with suppress(OSError, LinkError):
                self.board.close()
        for line in self._lines:
            line.close()


@contextmanager
def running(elf: Path, seed: int = 0, shift: int = DEFAULT_SHIFT) -> Iterator[HilRobot]:
    robot = HilRobot(elf, seed=seed, shift=shift)
    try:
        yield robot
    finally:
        robot.close()
