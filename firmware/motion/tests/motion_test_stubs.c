/*
 * motion_test_stubs.c - the stand-in for the robot adapter (motion_io.c) in the unit tests:
 * the tests write motion_in themselves and read motion_out, no robot layer involved.
 */
#include "motion_io.h"

motion_input_t motion_in;
motion_output_t motion_out;
unsigned motion_test_gyro_calibrations;

void motion_io_read(void)
{
}

void motion_io_write(void)
{
}

void motion_io_calibrate_gyros(void)
{
    motion_test_gyro_calibrations++;
}

/* The robot layer's default standing pose: knees bent 30 degrees, feet flat, elbows bent. */
void motion_io_standing_pose(float *t)
{
    const float deg = 0.0174532925f;
    unsigned i;
    for (i = 0; i < JOINT_COUNT; i++) {
        t[i] = 0.0f;
    }
    t[JOINT_LEFT_HIP_PITCH] = t[JOINT_RIGHT_HIP_PITCH] = 15.0f * deg;
    t[JOINT_LEFT_KNEE_PITCH] = t[JOINT_RIGHT_KNEE_PITCH] = -30.0f * deg;
    t[JOINT_LEFT_ANKLE_PITCH] = t[JOINT_RIGHT_ANKLE_PITCH] = 15.0f * deg;
    t[JOINT_LEFT_ELBOW_PITCH] = t[JOINT_RIGHT_ELBOW_PITCH] = 20.0f * deg;
    t[JOINT_LEFT_SHOULDER_ROLL] = 8.0f * deg;
    t[JOINT_RIGHT_SHOULDER_ROLL] = -8.0f * deg;
}
