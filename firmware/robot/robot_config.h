/*
 * robot_config.h - internal to the robot layer: the joint-model parameters and the standing
 * pose (see robot_config.c). The public view is robot.h.
 */
#ifndef ROBOT_CONFIG_H
#define ROBOT_CONFIG_H

/* Register the joint and pose parameters (defaults applied) and compute the hold pose. */
void robot_config_init(void);

/* Recompute robot_hold_pose from robot.stand_knee_bend_deg (it may be tuned at run time). */
void robot_config_update_pose(void);

#endif /* ROBOT_CONFIG_H */
