/*
 * fw_app.c - start-up of the application modules, in control-cycle order.
 *
 * The order of the hooks is the order of one control cycle: read and filter the sensors, run
 * the motion pipeline (head path, the active motion module, balance, head reflex), then send
 * the servo targets. Modules add themselves here with one line each.
 *
 * Stored parameters are loaded afterwards, by fw_start(), once every module has registered.
 */
#include "fw_app.h"

#include "motion.h"
#include "robot.h"
#include "sched.h"

void fw_app_init(void)
{
    robot_init();

    /* 1. Sensors in: present joint angles, filtered IMU, bus statistics. */
    (void)sched_add_hook(robot_sensors_cycle);

    /* 2. Motion pipeline: reads robot_gyro_rad_s / robot_joint_present, writes
     *    robot_joint_target. Register its hooks here, between sensors and servo output. */
    motion_init();

    /* 3. Servo output last: SYNC_WRITE of the targets, torque enable. */
    (void)sched_add_hook(robot_servo_output_cycle);
}
