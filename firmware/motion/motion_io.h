/*
 * motion_io.h - the motion layer's only coupling to the robot layer: sensor inputs and joint
 * outputs in one struct each.
 *
 * motion_io.c copies between these and the robot layer's globals (robot.h), so the motion
 * modules and their unit tests never depend on the robot layer directly. Torque on/off and the
 * emergency stop are not here: they are the core's fw_flags, shared with the robot layer.
 */
#ifndef MOTION_IO_H
#define MOTION_IO_H

#include <stdint.h>

#include "joints.h"

typedef struct {
    float joint_present[JOINT_COUNT]; /* rad */
    float joint_load[JOINT_COUNT];    /* signed fraction of the servo's torque */
    float gyro_rad_s[3];              /* x roll, y pitch, z yaw; filtered */
    float accel_g[3];
} motion_input_t;

typedef struct {
    float joint_target[JOINT_COUNT];  /* rad */
} motion_output_t;

extern motion_input_t motion_in;
extern motion_output_t motion_out;

/* Fill motion_in from the robot layer (no-op without it). */
void motion_io_read(void);
/* Hand motion_out to the robot layer (no-op without it). */
void motion_io_write(void);
/* Start the robot layer's gyro zero-rate calibration (the robot must keep still). */
void motion_io_calibrate_gyros(void);
/* The robot's standing pose (rad per joint), as its parameters give it now. */
void motion_io_standing_pose(float *targets);

#endif /* MOTION_IO_H */
