"""The IMU reaches the firmware as ADC counts and comes out as the rates and accelerations
the motion code reads: signs, scale and bias correction checked against MuJoCo's truth."""

from __future__ import annotations

import struct

import numpy as np

from firmware_bridge.sim.headless import headless_robot
from workbench.acquire.session import load_bias
from workbench.introspect.program import Program


def test_firmware_gyro_and_accel_follow_the_true_motion(sim_library) -> None:
    with headless_robot(sim_library, seed=3) as (robot, link):
        program = Program.load(sim_library)
        bias = load_bias(program, link.hello)
        gyro_at = program.resolve("robot_gyro_rad_s").address + bias
        accel_at = program.resolve("robot_accel_g").address + bias
        robot.advance_us(1_000_000)  # standing still: the bias calibration (0.5 s) is done
        still = struct.unpack("<3f", link.read_memory(accel_at, 12))
        assert abs(still[2] - 1.0) < 0.05 and abs(still[0]) < 0.05
        assert np.abs(struct.unpack("<3f", link.read_memory(gyro_at, 12))).max() < 0.05
        robot.push(25.0, direction_deg=90.0, duration_s=0.1)  # sideways: a roll rate
        firmware, truth = [], []
        for _ in range(60):
            robot.advance_us(10_000)
            firmware.append(struct.unpack("<3f", link.read_memory(gyro_at, 12)))
            truth.append(robot.world.data.sensordata[:3].copy())
    fw, tr = np.array(firmware), np.array(truth)
    roll_fw, roll_tr = fw[:, 0], tr[:, 0]
    assert np.abs(roll_tr).max() > 0.3  # the push really rolled it
    assert np.corrcoef(roll_fw, roll_tr)[0, 1] > 0.9  # same sign, same shape
    # Same scale (the filter lags a little and the noise is real, hence the tolerance).
    assert 0.8 < np.abs(roll_fw).max() / np.abs(roll_tr).max() < 1.2
