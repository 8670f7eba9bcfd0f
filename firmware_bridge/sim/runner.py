"""Paces the simulated robot on a background thread and carries its UART bytes.

In real time (the default) virtual time follows the wall clock, scaled by ``speed``; the
thread sleeps until the next control-cycle boundary but wakes at once when the host writes,
so a request is answered within a fraction of a millisecond instead of at the next tick.
With ``realtime=False`` it advances in fixed steps as fast as the CPU allows. Host-to-firmware
bytes the firmware cannot take yet wait here; firmware-to-host bytes collect in a bounded
buffer (oldest dropped and counted, as a UART overrun would) until ``read`` takes them.
With a ``body`` (a :class:`~.robot.SimRobot`) time advances through it, so physics, servos and
sensors move in lockstep with the firmware; without one the firmware runs with silent buses.
"""

from __future__ import annotations

import threading
import time
from typing import TYPE_CHECKING

from .library import SimLibrary

if TYPE_CHECKING:
    from .robot import SimRobot

CYCLE_US = 10_000  # the sim platform's timer period (fwsim_advance_us ticks every 10 ms)
MAX_ADVANCE_US = 100_000  # per call: catch up after a stall in steps, never in one leap


class SimRunnerError(RuntimeError):
    """The runner stopped (closed, or its thread failed)."""


class SimRunner:
    """Drives one ``SimLibrary``; thread-safe ``write``/``read`` for the host side."""

    def __init__(
        self,
        library: SimLibrary,
        *,
        realtime: bool = True,
        speed: float = 1.0,
        step_us: int = 1000,
        rx_limit: int = 1 << 20,
        body: SimRobot | None = None,
    ) -> None:
        if speed <= 0:
            raise ValueError(f"speed must be positive, got {speed}")
        if not 1 <= step_us <= MAX_ADVANCE_US:
            raise ValueError(f"step_us must be in 1..{MAX_ADVANCE_US}, got {step_us}")
        self.library = library
        self.body = body
        self._advance = body.advance_us if body is not None else library.advance_us
        self.realtime = realtime
        self.speed = speed
        self.step_us = step_us
        self.rx_limit = rx_limit
        self.rx_overflow_bytes = 0
        self._cond = threading.Condition()
        self._wake = threading.Event()
        self._to_fw = bytearray()
        self._from_fw = bytearray()
        self._running = False
        self._failure: BaseException | None = None
        self._thread: threading.Thread | None = None

    # --- host side ---------------------------------------------------------------------

    def start(self) -> None:
        if self._thread is not None:
            raise SimRunnerError("runner already started")
        self._running = True
        self._thread = threading.Thread(target=self._run, name="fwsim-runner", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        with self._cond:
            self._running = False
            self._cond.notify_all()
        self._wake.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join()

    @property
    def alive(self) -> bool:
        return self._running and self._failure is None

    def _check(self) -> None:
        if self._failure is not None:
            raise SimRunnerError(f"simulated robot stopped: {self._failure}") from self._failure
        if not self._running:
            raise SimRunnerError("simulated robot is not running")

    def write(self, data: bytes) -> int:
        with self._cond:
            self._check()
            self._to_fw += data
        self._wake.set()
        return len(data)

    @property
    def in_waiting(self) -> int:
        with self._cond:
            return len(self._from_fw)

    @property
    def out_waiting(self) -> int:
        with self._cond:
            return len(self._to_fw)

    def read(self, size: int, timeout: float | None) -> bytes:
        """pyserial semantics: up to ``size`` bytes, blocking until all came or ``timeout``."""
        deadline = None if timeout is None else time.monotonic() + timeout
        with self._cond:
            while len(self._from_fw) < size:
                if self._failure is not None or not self._running:
                    if self._from_fw:
                        break
                    self._check()
                remaining = None if deadline is None else deadline - time.monotonic()
                if remaining is not None and remaining <= 0:
                    break
                self._cond.wait(remaining)
            out = bytes(self._from_fw[:size])
            del self._from_fw[:size]
            return out

    def discard_input(self) -> None:
        with self._cond:
            self._from_fw.clear()

    def discard_output(self) -> None:
        with self._cond:
            self._to_fw.clear()

    # --- firmware side (runner thread, or a headless caller when no thread runs) -------

    def step(self, us: int) -> None:
        """Feed pending input, advance virtual time by ``us`` and collect the output."""
        self._feed()
        self._advance(us)
        self._feed()  # the main loop may have freed receive space
        self._collect()

    def _feed(self) -> None:
        with self._cond:
            if not self._to_fw:
                return
            pending = bytes(self._to_fw)
        accepted = self.library.pc_to_fw(pending)
        with self._cond:
            del self._to_fw[:accepted]

    def _collect(self) -> None:
        out = self.library.fw_to_pc()
        if not out:
            return
        with self._cond:
            self._from_fw += out
            overflow = len(self._from_fw) - self.rx_limit
            if overflow > 0:
                del self._from_fw[:overflow]
                self.rx_overflow_bytes += overflow
            self._cond.notify_all()

    def _run(self) -> None:
        try:
            if self.realtime:
                self._run_realtime()
            else:
                while self._running:
                    self.step(self.step_us)
        except BaseException as exc:  # the host must hear of it, not hang on a dead thread
            self._failure = exc
        finally:
            with self._cond:
                self._cond.notify_all()

    def _run_realtime(self) -> None:
        lib = self.library
        wall0 = time.monotonic()
        virtual0 = lib.time_us()
        while self._running:
            self._wake.clear()
            target = virtual0 + int((time.monotonic() - wall0) * self.speed * 1e6)
            behind = target - lib.time_us()
            if behind > 0:
                self.step(min(behind, MAX_ADVANCE_US))
                if behind > MAX_ADVANCE_US:
                    continue
            else:
                # Ahead of (or at) the wall clock: serve host bytes without moving time.
                self.step(0)
            now_virtual = lib.time_us()
            next_tick = (now_virtual // CYCLE_US + 1) * CYCLE_US
            wait_s = max(0.0, (next_tick - now_virtual) / 1e6 / self.speed)
            with self._cond:
                if self._to_fw:
                    wait_s = min(wait_s, 0.0005)  # firmware buffer was full: try again soon
            self._wake.wait(wait_s)
