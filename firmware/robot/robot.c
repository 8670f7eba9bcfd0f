/*
 * robot.c - the robot layer's start-up, its two control-cycle hooks and the joint targets
 * (see robot.h); the work is done by robot_config.c, robot_servos.c and robot_sensors.c.
 */
#include "robot.h"

#include "fw_main.h"

#include "robot_config.h"
#include "robot_sensors.h"
#include "robot_servos.h"

float robot_joint_target[JOINT_COUNT];
float robot_joint_present[JOINT_COUNT];
float robot_joint_load[JOINT_COUNT];
uint32_t robot_manual_mask;
float robot_manual_target[JOINT_COUNT];

void robot_init(void)
{
    unsigned j;
    robot_config_init();
    robot_servos_register_params();
    robot_sensors_register_params();
    robot_hold();
    robot_manual_mask = 0;
    for (j = 0; j < JOINT_COUNT; j++) {
        robot_joint_present[j] = 0.0f;
        robot_joint_load[j] = 0.0f;
        robot_manual_target[j] = 0.0f;
    }
    robot_servos_init();
    robot_sensors_init();
}

void robot_hold(void)
{
    robot_standing_pose(robot_joint_target);
}

void robot_standing_pose(float *targets)
{
    unsigned j;
    robot_config_update_pose();
    for (j = 0; j < JOINT_COUNT; j++) {
        targets[j] = robot_hold_pose[j];
    }
}

void robot_calibrate_gyros(void)
{
    robot_sensors_start_calibration();
}

void robot_sensors_cycle(void)
{
    robot_config_update_pose();
    robot_servos_cycle_begin();
    robot_sensors_update();
}

void robot_servo_output_cycle(void)
{
    robot_servos_output();
}

void robot_bus_poll(void)
{
    robot_servos_poll();
}

void robot_adc_sample(void)
{
    robot_sensors_sample();
}
