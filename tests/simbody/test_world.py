"""The simulated body: model shape, standing, falling, determinism, servo path, placement."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from firmware_bridge.simbody import World
from firmware_bridge.simbody import dynamixel as dxl
from firmware_bridge.simbody.joints import JOINT_NAMES, JOINTS, joint, standing_pose


def send_pose_over_buses(world: World, pose: dict[str, float]) -> None:
    """What the firmware does: torque on and goal positions as SYNC_WRITE bytes per bus."""
    for b, bus in enumerate(world.buses):
        ids = [j.servo_id for j in JOINTS if j.bus == b]
        t = world.time_s * 1e6
        for packet in (
            dxl.sync_write(dxl.TORQUE_ENABLE, {i: b"\x01" for i in ids}),
            dxl.sync_write(dxl.GOAL_POSITION, {
                j.servo_id: j.rad_to_units(pose[j.name]).to_bytes(2, "little")
                for j in JOINTS if j.bus == b}),
        ):
            t += len(packet) * bus.byte_time_us
            assert bus.transmit(packet, t) == []


def read_present_position(world: World, name: str) -> int:
    j = joint(name)
    bus = world.buses[j.bus]
    (reply,) = bus.transmit(dxl.build_packet(j.servo_id, dxl.READ,
                                             bytes([dxl.PRESENT_POSITION, 2])), 0.0)
    return int.from_bytes(dxl.parse_status(reply.data).params, "little")


def test_model_is_a_21_dof_kid_size_humanoid() -> None:
    world = World()
    m, d = world.model, world.data
    assert m.nu == 21 and m.nv == 6 + 21
    hinge_names = {m.joint(i).name for i in range(m.njnt)} - {"root"}
    assert hinge_names == set(JOINT_NAMES) and len(JOINT_NAMES) == 21
    assert {m.actuator(i).name for i in range(m.nu)} == set(JOINT_NAMES)
    assert set(JOINT_NAMES) >= {"waist_yaw", "head_pan", "head_tilt", "left_knee_pitch"}
    assert 2.5 < m.body_subtreemass[m.body("pelvis").id] < 3.5
    head = m.geom("head").id
    top = d.geom_xpos[head][2] + m.geom_size[head][0]
    assert 0.45 < top < 0.6
    for side in ("left", "right"):
        thigh = np.linalg.norm(m.body_pos[m.body(f"{side}_shank").id])
        shank = np.linalg.norm(m.body_pos[m.body(f"{side}_ankle").id])
        assert thigh == pytest.approx(shank)
        assert m.geom_type[m.geom(f"{side}_foot").id] == mujoco.mjtGeom.mjGEOM_BOX
    assert {m.sensor(i).name for i in range(m.nsensor)} == {"imu_gyro", "imu_accel"}
    assert m.opt.timestep <= 0.002
    assert all(m.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH for g in range(m.ngeom))


def test_stands_for_ten_seconds_on_bus_commands() -> None:
    world = World(seed=1)
    start = world.ground_truth()
    send_pose_over_buses(world, standing_pose())
    lowest_height = start.height_m
    for _ in range(100):
        world.advance(0.1)
        truth = world.ground_truth()
        lowest_height = min(lowest_height, truth.height_m)
        assert not truth.fallen
    assert truth.time_s == pytest.approx(10.0)
    assert truth.tilt_deg < 5.0
    assert lowest_height > start.height_m - 0.02
    assert truth.left_foot_contact and truth.right_foot_contact
    assert truth.impact_time_s is None and truth.fall_time_s is None


@pytest.mark.parametrize("direction_deg", [0.0, 90.0, 180.0, 270.0])
def test_a_shove_topples_it(direction_deg: float) -> None:
    world = World(seed=2)
    world.advance(0.5)
    world.push(40.0, direction_deg, duration_s=0.2)
    world.advance(3.0)
    truth = world.ground_truth()
    assert truth.fallen
    assert truth.fall_time_s is not None and 0.5 < truth.fall_time_s < 3.5
    assert truth.impact_time_s is not None and truth.impact_time_s >= truth.fall_time_s
    assert truth.tilt_deg > 60.0
    # It fell the way it was pushed.
    x, y, _ = truth.torso_position
    a = math.radians(direction_deg)
    assert x * math.cos(a) + y * math.sin(a) > 0.1


def test_a_light_touch_does_not() -> None:
    world = World(seed=2)
    world.advance(0.5)
    world.push(3.0, 0.0, duration_s=0.1)
    world.advance(3.0)
    assert not world.ground_truth().fallen


def test_a_push_with_a_rise_time_builds_up_then_holds() -> None:
    world = World(seed=2)
    world.advance(0.5)
    world.push(6.0, 90.0, duration_s=1.0, rise_s=0.4)
    applied = []
    torso = world.model.body("torso").id
    for _ in range(round(1.2 / world.timestep)):
        world.step()
        applied.append(float(world.data.xfrc_applied[torso, 1]))
    steps_per_s = 1.0 / world.timestep
    # Linear from 0 over 0.4 s (sampled at each step's start), then 6 N, then nothing.
    assert applied[0] == pytest.approx(0.0, abs=1e-9)
    assert applied[round(0.2 * steps_per_s)] == pytest.approx(3.0, rel=0.02)
    assert applied[round(0.7 * steps_per_s)] == pytest.approx(6.0)
    assert applied[round(1.1 * steps_per_s)] == 0.0
    impulse = sum(applied) * world.timestep
    assert impulse == pytest.approx(6.0 * (1.0 - 0.4 / 2), rel=0.01)


def scenario(seed: int) -> tuple[np.ndarray, np.ndarray]:
    world = World(seed=seed)
    states, samples = [], []
    for tick in range(150):
        if tick == 50:
            world.push(25.0, 30.0, duration_s=0.15)
        if tick == 20:
            pose = standing_pose()
            pose["head_pan"] = 0.5
            send_pose_over_buses(world, pose)
        world.advance(0.01)
        states.append(world.state_vector())
        samples.append(world.take_adc_samples())
    return np.array(states), np.concatenate(samples)


def test_deterministic_for_a_fixed_seed() -> None:
    states_a, samples_a = scenario(5)
    states_b, samples_b = scenario(5)
    assert np.array_equal(states_a, states_b)
    assert np.array_equal(samples_a, samples_b)
    _, samples_c = scenario(6)
    assert not np.array_equal(samples_a, samples_c)
    assert len(samples_a) == 150 * 40  # 4 kHz over 1.5 s


@pytest.mark.parametrize(("side", "pitch_sign"), [("front", 1), ("back", -1)])
def test_lay_and_reset(side: str, pitch_sign: int) -> None:
    world = World()
    world.advance(0.2)
    world.lay(side)
    world.advance(1.0)
    truth = world.ground_truth()
    assert truth.fallen
    assert truth.pitch_deg * pitch_sign > 60.0
    assert truth.height_m < 0.15
    world.reset_standing()
    assert world.time_s == pytest.approx(1.2)  # the clock runs on
    world.advance(2.0)
    truth = world.ground_truth()
    assert not truth.fallen and truth.impact_time_s is None and truth.tilt_deg < 5.0


def test_torque_off_over_the_bus_lets_it_collapse() -> None:
    world = World()
    for bus in world.buses:
        bus.transmit(dxl.build_packet(dxl.BROADCAST_ID, dxl.WRITE,
                                      bytes([dxl.TORQUE_ENABLE, 0])), 0.0)
    world.advance(3.0)
    assert world.ground_truth().fallen


def test_present_position_and_moving_speed() -> None:
    world = World()
    j = joint("head_pan")
    servo = world.servo_for("head_pan")
    assert abs(read_present_position(world, "head_pan") - 512) <= 1
    # 100 units of 0.111 rpm = 1.16 rad/s: 60 degrees take about 0.9 s.
    goal = j.rad_to_units(math.radians(60.0))
    servo.write_params(bytes([dxl.MOVING_SPEED, 100, 0]))
    world.buses[j.bus].transmit(dxl.build_packet(j.servo_id, dxl.WRITE, bytes(
        [dxl.GOAL_POSITION, goal & 0xFF, goal >> 8])), 0.0)
    world.advance(0.3)
    angle = world.joint_angles()[JOINT_NAMES.index("head_pan")]
    assert 0.2 < angle < 0.45
    world.advance(1.5)
    assert abs(read_present_position(world, "head_pan") - goal) <= 4


def test_bad_arguments_are_refused() -> None:
    world = World()
    with pytest.raises(ValueError):
        world.push(float("nan"))
    with pytest.raises(ValueError):
        world.push(10.0, duration_s=0.0)
    with pytest.raises(ValueError):
        world.push(10.0, duration_s=1.0, rise_s=1.5)
    with pytest.raises(ValueError):
        world.push(10.0, duration_s=1.0, rise_s=-0.1)
    with pytest.raises(ValueError):
        world.lay("side")
    with pytest.raises(KeyError):
        world.servo_for("tail")


def test_bench_reports_its_figures() -> None:
    from firmware_bridge.simbody import bench

    result = bench.run(seconds=2.0)
    assert result.simulated_s == pytest.approx(2.0)
    assert result.wall_s > 0 and result.realtime_factor > 0
    # Factory return delay (500 us): each query costs about 704 us of bus time.
    assert all(12 <= q <= 15 for q in result.queries_per_cycle)
    print(f"\nbody + servo + sensor emulation: {result.realtime_factor:.1f}x real time, "
          f"{result.wall_us_per_cycle:.0f} us per 10 ms cycle, queries per cycle per bus "
          f"{result.queries_per_cycle}")


@pytest.mark.parametrize("yaw_deg", [0.0, 90.0, -135.0])
def test_heading_survives_lying_down(yaw_deg: float) -> None:
    world = World(seed=0)
    half = math.radians(yaw_deg) / 2
    turn = np.array([math.cos(half), 0.0, 0.0, math.sin(half)])
    for place in (world.reset_standing, lambda: world.lay("front"), lambda: world.lay("back")):
        place()
        # Turn the placed body about the vertical: its heading must turn with it.
        quat = np.empty(4)
        mujoco.mju_mulQuat(quat, turn, world.data.qpos[3:7].copy())
        world.data.qpos[3:7] = quat
        mujoco.mj_kinematics(world.model, world.data)
        assert math.isclose(world.heading_deg, yaw_deg, abs_tol=1e-6)
