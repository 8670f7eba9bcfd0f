/*
 * robot_servos.h - internal to the robot layer: the two Dynamixel buses, the joint servos on
 * them, goal output and present-position read-back (see robot_servos.c).
 */
#ifndef ROBOT_SERVOS_H
#define ROBOT_SERVOS_H

#include "fw_platform.h"

void robot_servos_init(void);
void robot_servos_register_params(void);
/* Start of a cycle: roll the bus counters over and read present angles. */
void robot_servos_cycle_begin(void);
/* End of a cycle: send targets and torque state. */
void robot_servos_output(void);
void robot_servos_poll(void);

#endif /* ROBOT_SERVOS_H */
