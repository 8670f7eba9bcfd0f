"""The firmware really drives the simulated body, through sim:// and the PC protocol.

Every effect here goes the long way: a memory or parameter write over the protocol changes a
firmware global, the robot layer turns it into Dynamixel bytes on its bus, the emulated servo
changes its goal or torque, MuJoCo moves the joint, and the test reads the joint from the
simulator's ground truth.
"""

from __future__ import annotations

import math
import struct

from wait_support import wait_for

from firmware_bridge.simbody import JOINT_NAMES, JOINTS

HEAD_PAN = JOINT_NAMES.index("head_pan")


def _set_torque(link, on: bool) -> None:
    # A masked write of the bitfield, read back to verify, as the workbench writes it.
    link.session.write("fw_flags.torque_on", "1" if on else "0")


def test_a_joint_target_written_to_firmware_memory_moves_the_mujoco_joint(sim_link) -> None:
    link = sim_link(realtime="0")
    robot = link.port.robot
    assert abs(robot.joint_angles()[HEAD_PAN] - 0.0) < 0.02  # standing pose: head straight
    # The workbench's hand on one joint: a manual target and its bit in the override mask.
    link.target.write_memory(link.address("robot_manual_target") + 4 * HEAD_PAN,
                             struct.pack("<f", 0.6))
    link.target.write_memory(link.address("robot_manual_mask"),
                             struct.pack("<I", 1 << HEAD_PAN))
    wait_for(lambda: abs(robot.joint_angles()[HEAD_PAN] - 0.6) < 0.01, "the head to turn")
    # And the firmware reads the new angle back from the servo's status replies.
    present = link.address("robot_joint_present") + 4 * HEAD_PAN
    wait_for(lambda: abs(struct.unpack("<f", link.target.read_memory(present, 4))[0] - 0.6)
             < 0.01, "the present angle to follow")


def test_a_joint_offset_parameter_moves_the_servo(sim_link) -> None:
    link = sim_link(realtime="0")
    robot = link.port.robot
    # An assembly offset of +100 units says the joint's zero is 100 units further on: the
    # firmware sends 100 units more for the same target, so the real joint turns 29 degrees.
    link.target.params.set("joint.head_pan.offset", 100)
    expected = 100 * math.radians(300.0) / 1024.0
    wait_for(lambda: abs(robot.joint_angles()[HEAD_PAN] - expected) < 0.01, "the offset move")


def test_torque_off_makes_the_robot_collapse_and_on_holds_it_again(sim_link) -> None:
    link = sim_link(realtime="0")
    robot = link.port.robot
    standing = robot.ground_truth().height_m
    _set_torque(link, False)
    wait_for(lambda: robot.ground_truth().height_m < standing - 0.08, "the robot to collapse")
    assert robot.world.servo_for("left_knee_pitch").torque_enabled is False
    robot.reset_standing()
    _set_torque(link, True)
    wait_for(lambda: robot.world.servo_for("left_knee_pitch").torque_enabled, "torque on")


def test_pushes_and_ground_truth_are_reachable_through_the_port(sim_link) -> None:
    link = sim_link(realtime="0")
    robot = link.port.robot
    truth = robot.ground_truth()
    assert not truth.fallen and truth.tilt_deg < 3.0
    assert truth.left_foot_contact and truth.right_foot_contact
    robot.push(40.0, direction_deg=90.0, duration_s=0.2)  # 8 N s to its left: topples it
    fallen = wait_for(lambda: (t := robot.ground_truth()).fallen and t, "the fall")
    assert fallen.fall_time_s is not None
    # It went down to its left (+y). The torso's place says so whatever way it tumbled; its
    # Euler roll does not, once the body has spun about more than one axis.
    assert fallen.torso_position[1] > truth.torso_position[1] + 0.05
    robot.lay("back")
    assert robot.ground_truth().pitch_deg < -60.0


def test_status_queries_counted_by_firmware_and_servos_agree(sim_link) -> None:
    link = sim_link(realtime="0")
    robot = link.port.robot
    stats = link.address("robot_bus_stats")

    def firmware_queries() -> int:
        return struct.unpack("<I", link.target.read_memory(stats, 4))[0]

    wait_for(lambda: link.target.status.get().cycle_counter > 50, "50 cycles")
    per_cycle = firmware_queries()
    # The servo side: replies per cycle on both buses (only READs are answered at level 1).
    # The counter and the replies are read one after the other while the robot runs as fast
    # as it can (20 times real time and more): over 1,000 cycles the few that pass between the
    # two reads no longer matter.
    c0, r0 = link.target.status.get().cycle_counter, sum(b.stats.replies for b in robot.world.buses)
    wait_for(lambda: link.target.status.get().cycle_counter > c0 + 1000, "1000 more cycles")
    c1, r1 = link.target.status.get().cycle_counter, sum(b.stats.replies for b in robot.world.buses)
    servo_rate = (r1 - r0) / (c1 - c0)
    assert 20 <= per_cycle <= 32
    assert abs(servo_rate - per_cycle) <= 2.0


def test_joint_model_defaults_match_the_body_wiring(sim_link) -> None:
    link = sim_link(realtime="0")
    values = {info.name: info.value for info in link.target.params.list()}
    for j in JOINTS:
        prefix = f"joint.{j.name}."
        assert values[prefix + "id"] == j.servo_id, j.name
        assert values[prefix + "bus"] == j.bus, j.name
        assert values[prefix + "reversed"] == (j.direction < 0), j.name
        assert values[prefix + "offset"] == j.offset_units, j.name
        assert values[prefix + "min_deg"] == j.range_deg[0], j.name
        assert values[prefix + "max_deg"] == j.range_deg[1], j.name


def test_without_a_body_the_buses_are_silent_and_the_firmware_stays_healthy(sim_link) -> None:
    link = sim_link(realtime="0", body="0")
    assert link.port.robot is None
    stats = link.address("robot_bus_stats")
    wait_for(lambda: link.target.status.get().cycle_counter > 100, "100 cycles")
    queries, timeouts, total_timeouts = struct.unpack(
        "<III", link.target.read_memory(stats, 12))
    assert queries == 0 and timeouts > 0 and total_timeouts > 100
    assert link.target.status.get().overruns == 0


def test_workbench_info_still_works_on_the_simulated_robot(sim_library, capsys) -> None:
    import json

    from workbench.cli import main

    assert main(["info", "sim://?storage=none", "--json", "--sample", "0.3"]) == 0
    report = json.loads(capsys.readouterr().out)
    assert report["firmware"] == "humanoid-core" and report["overruns"] == 0
    assert 80 <= report["cycle_rate_hz"] <= 120  # real time, with the body on by default
