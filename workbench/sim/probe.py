"""The scenario's hand on the firmware: reads and writes by C access path, as the workbench's.

A :class:`FirmwareProbe` joins the running image's ELF (``workbench.introspect.Program``) to
the direct link through an acquisition ``Session``, which adds the load bias that HELLO's
anchor gives and checks the build-id, so addresses come from the debug info rather than from
fixed offsets. Per cycle it reads the head reflex's trigger counter (MOTION_STATE) and the
servo and motion-module joint targets (``motion_out.joint_target``, ``motion_targets``);
``set_torque`` flips ``fw_flags.torque_on`` by a masked write, verified by reading it back.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from firmware_bridge.humanoid import MotionCommand, MotionState
from firmware_bridge.sim.direct import DirectLink
from firmware_bridge.simbody import JOINT_NAMES
from workbench.acquire.session import Session
from workbench.introspect.program import Program

from .spec import ScenarioError

JOINT_TARGETS = "motion_out.joint_target"  # what goes to the servos, balance included
MOTION_TARGETS = "motion_targets"  # the active motion module's own, before balance
TORQUE_ON = "fw_flags.torque_on"


class FirmwareProbe:
    """Reads and writes one running simulated firmware's globals by path."""

    def __init__(self, link: DirectLink, elf: Path) -> None:
        self.link = link
        # The direct link offers the reads and masked writes a Session uses here.
        self.session = Session(Program.load(elf), link)  # type: ignore[arg-type]
        self._floats = np.dtype("<f4" if self.session.codec.byte_order == "little" else ">f4")
        self._joint_targets = self._joint_array(JOINT_TARGETS)
        self._motion_targets = self._joint_array(MOTION_TARGETS)

    def _joint_array(self, path: str) -> tuple[int, int]:
        node = self.session.resolve(path)
        size = len(JOINT_NAMES) * self._floats.itemsize
        if node.size != size:
            raise ScenarioError(f"{path} has {node.size} bytes, expected {size}: "
                                f"one float per joint ({len(JOINT_NAMES)})")
        return self.session.runtime_address(node), size

    def reflex_triggers(self) -> int:
        """How often the head reflex has fired since the firmware started."""
        return MotionState.decode(self.link.request(MotionCommand.STATE)).reflex_triggers

    def joint_targets(self) -> np.ndarray:
        """The servo targets of every joint (rad, ``JOINT_NAMES`` order), balance included."""
        return self._read_floats(*self._joint_targets)

    def motion_targets(self) -> np.ndarray:
        """The active motion module's joint targets, before balance adds its corrections."""
        return self._read_floats(*self._motion_targets)

    def _read_floats(self, address: int, size: int) -> np.ndarray:
        return np.frombuffer(self.link.read_memory(address, size), dtype=self._floats)

    def set_torque(self, on: bool) -> None:
        """Torque on or off by the ``fw_flags.torque_on`` bit, as the workbench writes it."""
        self.session.write(TORQUE_ON, "1" if on else "0")
