"""The standing pose follows its parameter: ``robot.stand_knee_bend_deg`` on the simulated body.

The Stand module holds the robot layer's standing pose, so changing the knee bend at run time
must move the firmware's joint targets and, through the emulated servos, the body's knees
(MuJoCo's own joint angles), with the hips and ankles taking half the bend each so that the
feet stay flat and the torso upright.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from firmware_bridge.humanoid import MotionCommand, MotionModule, encode_select
from firmware_bridge.sim.headless import headless_robot
from firmware_bridge.simbody import JOINT_NAMES

BEND_DEG = 45.0  # the default is 30
SETTLE_S = 3.0  # motion.stand_time_ms is 1 s; the servos follow at their speed limit


def test_the_stand_module_holds_the_knee_bend_the_parameter_sets(sim_library: Path) -> None:
    with headless_robot(sim_library, seed=0) as (robot, link):
        for _ in range(100):
            robot.advance_us(10_000)
        link.param_set("robot.stand_knee_bend_deg", BEND_DEG)
        link.request(MotionCommand.SELECT, encode_select(MotionModule.STAND))
        for _ in range(round(SETTLE_S * 100)):
            robot.advance_us(10_000)
        angles = dict(zip(JOINT_NAMES, robot.joint_angles(), strict=True))
        truth = robot.ground_truth()
    for side in ("left", "right"):
        # The body itself, within 2 degrees of the new pose (servo deadband and load).
        assert math.degrees(angles[f"{side}_knee_pitch"]) == pytest.approx(-BEND_DEG, abs=2.0)
        assert math.degrees(angles[f"{side}_hip_pitch"]) == pytest.approx(BEND_DEG / 2, abs=2.0)
        assert math.degrees(angles[f"{side}_ankle_pitch"]) == pytest.approx(BEND_DEG / 2, abs=2.0)
    assert not truth.fallen and truth.tilt_deg < 5.0  # still standing upright on flat feet

