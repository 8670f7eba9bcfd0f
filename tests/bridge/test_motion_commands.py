"""The motion and robot commands (0x40-0x49) end to end against the in-process simulated
robot (``sim://``, firmware alone, virtual time following the wall clock so that a 2 s action
is still running when the next request arrives): each command's effect as
the firmware reports it in MOTION_STATE, and malformed requests refused with their status
while nothing changes. Conditions are awaited with a deadline, never a fixed sleep."""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
from bridge_support import sim_url

from firmware_bridge.errors import RemoteError
from firmware_bridge.humanoid import (
    HeadPath,
    HumanoidMotion,
    MotionCommand,
    MotionModule,
    MotionState,
    motion_for,
)
from firmware_bridge.native import SIM_LIBRARY
from firmware_bridge.protocol import Capability, Status
from firmware_bridge.schemes import open_target
from firmware_bridge.target import Target

pytestmark = pytest.mark.timeout(60)

DEADLINE_S = 20.0


@pytest.fixture
def target(tmp_path: Path, native_file) -> Iterator[Target]:
    native_file(SIM_LIBRARY)
    with open_target(sim_url(tmp_path / "params.bin", body="0")) as t:
        yield t


@pytest.fixture
def motion(target: Target) -> HumanoidMotion:
    client = motion_for(target)
    assert client is not None, "the simulated humanoid announces its motion commands"
    return client


def wait_for(motion: HumanoidMotion, condition: Callable[[MotionState], bool]) -> MotionState:
    deadline = time.monotonic() + DEADLINE_S
    while True:
        state = motion.state()
        if condition(state):
            return state
        if time.monotonic() > deadline:
            raise AssertionError(f"condition not reached within {DEADLINE_S} s: {state}")
        time.sleep(0.01)


def test_hello_announces_motion_commands(target: Target, motion: HumanoidMotion) -> None:
    assert Capability.MOTION in target.hello.capabilities
    assert motion.state().active == MotionModule.STAND


def test_torque_switch(target: Target, motion: HumanoidMotion) -> None:
    assert motion.set_torque(True) is True
    assert motion.state().torque_on
    assert motion.set_torque(False) is False
    assert not motion.state().torque_on
    with pytest.raises(RemoteError) as err:
        target.request(MotionCommand.TORQUE, bytes([2]))
    assert err.value.status == Status.BAD_VALUE


def test_walk_then_stop_hands_back_to_stand(motion: HumanoidMotion) -> None:
    assert motion.walk(0.12, 0.0, 0.2) == (0.12, 0.0, 0.2)
    walking = wait_for(motion, lambda s: s.active == MotionModule.WALK and s.walk_steps >= 4)
    assert walking.walk_velocity == (0.12, 0.0, 0.2)
    assert walking.support in (1, 2, 3)
    active, requested = motion.stop()
    assert requested == MotionModule.STAND
    assert active == MotionModule.WALK  # the walk decides when it is stable
    wait_for(motion, lambda s: s.active == MotionModule.STAND)


def test_walk_velocity_is_clamped_and_must_be_finite(
        target: Target, motion: HumanoidMotion) -> None:
    assert motion.walk(5.0)[0] == 1.0
    with pytest.raises(ValueError):
        motion.walk(float("nan"))
    with pytest.raises(RemoteError) as err:
        target.request(MotionCommand.WALK, b"\x00\x00")
    assert err.value.status == Status.BAD_LENGTH


def test_special_action_by_name_and_id(motion: HumanoidMotion) -> None:
    info = motion.special_action_info(4)
    assert info.name == "crouch" and info.count == 5
    assert motion.special_action("kick_left") == 2
    wait_for(motion, lambda s: s.active == MotionModule.SPECIAL and s.special_playing == 2)
    with pytest.raises(RemoteError) as err:
        motion.special_action("kick_right")  # one action at a time; the kick lasts 2 s
    assert err.value.status == Status.BUSY
    wait_for(motion, lambda s: s.special_playing == 255)
    assert motion.special_action(4) == 4
    wait_for(motion, lambda s: s.special_playing == 255 and s.active == MotionModule.SPECIAL)
    with pytest.raises(RemoteError) as err:
        motion.special_action("moonwalk")
    assert err.value.status == Status.BAD_VALUE


def test_select_rejects_unknown_modules(target: Target, motion: HumanoidMotion) -> None:
    with pytest.raises(RemoteError) as err:
        target.request(MotionCommand.SELECT, bytes([7]))
    assert err.value.status == Status.BAD_VALUE
    assert motion.state().requested == MotionModule.STAND


def test_head_path_look_at_and_scan(motion: HumanoidMotion) -> None:
    assert motion.head_path(HeadPath.SCAN) == HeadPath.SCAN
    with pytest.raises(RemoteError) as err:
        motion.head_path(HeadPath.LOOK_AT, pan_deg=170.0)
    assert err.value.status == Status.BAD_VALUE
    assert motion.state().head_path == HeadPath.SCAN
    assert motion.head_path(HeadPath.LOOK_AT, pan_deg=30.0, tilt_deg=10.0, time_ms=200) == 1


def test_emergency_stop_latches_until_torque_on(motion: HumanoidMotion) -> None:
    motion.emergency_stop()
    state = wait_for(motion, lambda s: s.estop)
    assert not state.torque_on and state.active == MotionModule.NONE
    with pytest.raises(RemoteError) as err:
        motion.walk(0.1)
    assert err.value.status == Status.BUSY
    assert motion.set_torque(True) is True
    state = wait_for(motion, lambda s: s.active == MotionModule.STAND)
    assert not state.estop and state.torque_on


def test_gyro_calibration_runs_and_refuses_a_second(motion: HumanoidMotion) -> None:
    motion.calibrate_gyro(200)
    with pytest.raises(RemoteError) as err:
        motion.calibrate_gyro(10)
    assert err.value.status == Status.BUSY
    wait_for(motion, lambda s: not s.calibrating)
    with pytest.raises(ValueError):
        motion.calibrate_gyro(0)
