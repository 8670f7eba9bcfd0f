/*
 * motion_io.c - the adapter between the robot layer's globals and motion_in / motion_out.
 *
 * This file alone includes robot.h; it is its own library (fw_motion_io) so the motion
 * modules' unit tests link a stand-in instead of the whole robot layer. Torque and emergency
 * stop are the core's fw_flags, which the robot layer turns into the servos' torque enable.
 */
#include "motion_io.h"

#include <string.h>

#include "robot.h"

motion_input_t motion_in;
motion_output_t motion_out;

void motion_io_read(void)
{
    memcpy(motion_in.joint_present, robot_joint_present, sizeof motion_in.joint_present);
    memcpy(motion_in.joint_load, robot_joint_load, sizeof motion_in.joint_load);
    memcpy(motion_in.gyro_rad_s, robot_gyro_rad_s, sizeof motion_in.gyro_rad_s);
    memcpy(motion_in.accel_g, robot_accel_g, sizeof motion_in.accel_g);
}

void motion_io_write(void)
{
    memcpy(robot_joint_target, motion_out.joint_target, sizeof motion_out.joint_target);
}

void motion_io_calibrate_gyros(void)
{
    robot_calibrate_gyros();
}

void motion_io_standing_pose(float *targets)
{
    robot_standing_pose(targets);
}
