"""Hardware in the loop under QEMU: the Cortex-M build drives the MuJoCo body in virtual time.

Why this shape. QEMU's ``-icount shift=N,sleep=off`` makes the guest's clock a pure function
of the instructions it executes (2^N ns each; an idle core jumps to its next timer deadline),
so the firmware's SysTick, ADC timer and timer-0 clock are exact and repeatable. What is not
exact is anything the host feeds in while the guest runs: QEMU's I/O thread moves socket bytes
into a UART whenever the host gets round to it, a moment of virtual time that changes with the
machine's load. So the host never feeds the guest while it runs. The board calls one hook,
``cm_hil_halt`` (firmware/platform/cortex_m/cm_hil.c), at every point where the outside world
must answer: each 10 ms cycle boundary (SysTick), each time the ADC interrupt has no body
sample left (every 2 ms, one physics step), each release of a servo line after a packet. The
host's gdbstub breakpoint stops the guest there, with QEMU's virtual clock standing still; the
host reads what the firmware sent (servo UART bytes, PC UART bytes: QEMU writes those
synchronously as the guest stores them), steps the body, and writes the answers into the
board's ``cm_hil`` block: IMU samples for the ADC queue, servo reply bytes with the timer-0
value at which each has arrived on the wire (the board's dual timer hands them to the servo
bus's receive ring then), PC request bytes. Stopping at cycle boundaries alone would not do:
a status query's reply is due 0.5 ms after its request, inside the cycle. QMP ``stop``/``cont``
would not do either: it stops at whatever instruction the guest is at when the command
arrives. A breakpoint stops at one exact instruction.

Known flaw: between the breakpoint and the VM's stop, QEMU 7.2 takes the core for idle and
warps the clock to the next timer deadline (measured: 113-167 us per stop, 3.6 ms per 10 ms
cycle). The runs stay repeatable, but the firmware loses that board time (docs/hil.md).

:func:`hil_robot` gives a scenario what :func:`firmware_bridge.sim.headless.headless_robot`
gives it: a body-and-firmware object (:class:`~.robot.HilRobot`) and a synchronous link
(:class:`~.link.HilLink`). For the window and the CLI, :mod:`.port` is the ``hil://`` port
(the board's PC UART, served by :mod:`.serve`, with the body as ``robot``).
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..qemu import build_image
from .board import DEFAULT_SHIFT, LockstepBoard
from .link import HilLink
from .robot import HilError, HilRobot

__all__ = ["DEFAULT_SHIFT", "HilError", "HilLink", "HilRobot", "LockstepBoard", "hil_robot"]


@contextmanager
def hil_robot(elf: Path | None = None, seed: int = 0,
              shift: int = DEFAULT_SHIFT) -> Iterator[tuple[HilRobot, HilLink]]:
    """A fresh board (the humanoid's Cortex-M image, built if ``elf`` is None) on a fresh body."""
    path = Path(elf) if elf is not None else build_image().elf
    robot = HilRobot(path, seed=seed, shift=shift)
    try:
        yield robot, HilLink(robot)
    finally:
        robot.close()
