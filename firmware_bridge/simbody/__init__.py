"""The simulated robot's body, without the firmware: physics, servos, sensors, ground truth.

A MuJoCo model of a 21-DOF kid-size humanoid (:mod:`.model`, joints in :mod:`.joints`), Robotis
Dynamixel protocol 1.0 servos emulated byte for byte on two timed buses (:mod:`.dynamixel`,
the packets and control table in :mod:`.dxl_protocol`), gyros and accelerometers as 10-bit ADC
counts (:mod:`.sensors`), and the :class:`World` that steps them together and reports ground
truth (:mod:`.world`, its records in :mod:`.records`); :mod:`.polling` turns the servos'
answers to the bus master's status polls into standing answers someone else can give. The
firmware's ``sim`` platform connects its own bus master and ADC driver to these; nothing here
imports Qt. Physics comes from the ``mujoco-core`` distribution (``import mujoco``, numpy its
only dependency) rather than the ``mujoco`` metapackage, which would add a studio, a WebAssembly
bundle, glfw and PyOpenGL.
"""

from __future__ import annotations

from .joints import JOINT_NAMES, JOINTS, standing_pose
from .records import GroundTruth
from .world import World

__all__ = ["JOINTS", "JOINT_NAMES", "GroundTruth", "World", "standing_pose"]
