/*
 * robot.h - the robot layer: the humanoid's joints, servos and inertial sensors as the motion
 * modules see them, on top of the Dynamixel bus master and the ADC low-pass filter.
 *
 * Motion code writes joint targets and reads sensors through the globals below, once per
 * control cycle, between the two robot hooks that fw_app_init() registers:
 *
 *   robot_sensors_cycle()       first: bus statistics of the cycle that ended, present joint
 *                               angles from the servos' replies, filtered and bias-corrected
 *                               gyro and accelerometer values, gyro bias calibration.
 *   ... motion pipeline ...     writes robot_joint_target[] (rad).
 *   robot_servo_output_cycle()  last: joint targets clamped to the joint limits, converted to
 *                               servo units and sent to each bus as one SYNC_WRITE; torque
 *                               enable follows fw_flags.torque_on && !fw_flags.estop.
 *
 * Until a motion module writes targets they hold the standing pose (robot_hold_pose), so the
 * robot stands as soon as torque is on. Between cycles the buses are served by
 * robot_bus_poll() (the UART interrupt on a board, the platform's event loop on a host) and
 * the ADC by robot_adc_sample() (the ADC interrupt: every channel is read and filtered at the
 * ADC rate, several kHz, so the filter sees every sample).
 *
 * The joint model (servo ID, bus, mounting direction, assembly offset, limits) is a table of
 * parameters "joint.<name>.{id,bus,reversed,offset,min_deg,max_deg}"; its defaults are the
 * wiring of the simulated robot (firmware_bridge/simbody/joints.py). Angles use the signs of
 * joints.h. Sensor axes are those of the torso IMU: x forward (roll rate), y left (pitch
 * rate, positive when leaning forward), z up (yaw rate); the accelerometer reads +1 g on z
 * when upright and still.
 */
#ifndef ROBOT_H
#define ROBOT_H

#include <stdint.h>

#include "dxl_bus.h"
#include "fw_platform.h"
#include "joints.h"

#define ROBOT_BUS_COUNT 2u
#define ROBOT_ADC_CHANNELS 6u /* gyro x, y, z, accel x, y, z */
#define ROBOT_ADC_GYRO_X 0u
#define ROBOT_ADC_ACCEL_X 3u

/* One joint's wiring and limits (each field is a parameter). */
typedef struct {
    uint8_t servo_id;
    uint8_t bus;
    uint8_t reversed;     /* 1: servo units fall as the joint angle grows (mirrored mounting) */
    int16_t offset_units; /* servo position of the joint's zero, minus 512 */
    float min_deg;
    float max_deg;
} robot_joint_config_t;

/* Bus figures of the last complete control cycle, summed over both buses. */
typedef struct {
    uint32_t status_queries;  /* status queries answered in the last cycle */
    uint32_t timeouts;        /* replies that never came in the last cycle */
    uint32_t total_timeouts;
    uint32_t total_corrupt;
    uint32_t control_packets; /* control packets sent in the last cycle */
} robot_bus_stats_t;

/* --- the interface to motion modules (keep these names) -------------------------------- */
extern float robot_joint_target[JOINT_COUNT];  /* rad, written by motion every cycle */
extern float robot_joint_present[JOINT_COUNT]; /* rad, from the servos' last replies */
extern float robot_joint_load[JOINT_COUNT];    /* fraction of the servo's torque, signed as the joint's angle */
extern float robot_gyro_rad_s[3];              /* filtered, bias-corrected */
extern float robot_accel_g[3];                 /* filtered */
extern uint16_t robot_adc_raw[ROBOT_ADC_CHANNELS];      /* last sample, counts */
extern uint16_t robot_adc_filtered[ROBOT_ADC_CHANNELS]; /* low-pass filtered, counts */
extern float robot_hold_pose[JOINT_COUNT];     /* rad: the standing pose */

/* --- the workbench's hand on single joints ------------------------------------------------- */
/* Joints whose bit (1 << joint) is set are sent robot_manual_target instead of the motion
 * pipeline's target: for calibrating offsets or trying one servo from the PC while the rest
 * of the robot keeps doing what motion tells it. 0 (no override) at start. */
extern uint32_t robot_manual_mask;
extern float robot_manual_target[JOINT_COUNT]; /* rad */

/* --- state the workbench watches ---------------------------------------------------------- */
extern robot_joint_config_t robot_joints[JOINT_COUNT];
extern dxl_bus_t robot_buses[ROBOT_BUS_COUNT];
extern robot_bus_stats_t robot_bus_stats;
extern uint8_t robot_torque_enabled;       /* what the servos were last told */
extern float robot_gyro_bias_counts[3];    /* zero-rate level of each gyro, counts */
extern uint8_t robot_present_valid[JOINT_COUNT]; /* 1 once the servo has reported */
extern uint32_t robot_adc_samples;         /* ADC samples filtered since start */

/* Reset every robot global, register the parameters and set up the buses of the platform the
 * core was started with (fw_platform(), fw_devices()); call after fw_init(). */
void robot_init(void);

/* The two control-cycle hooks (see above). */
void robot_sensors_cycle(void);
void robot_servo_output_cycle(void);

/* Advance both bus masters: call often between cycles (bus interrupt or event loop). */
void robot_bus_poll(void);

/* ADC interrupt: read every channel from the platform and filter it. */
void robot_adc_sample(void);

/* Set every joint target to the standing pose. */
void robot_hold(void);

/* The standing pose (rad per joint) from robot.stand_knee_bend_deg as it is now. */
void robot_standing_pose(float *targets);

/* Start a gyro bias calibration over robot.gyro_calib_cycles cycles (the robot must be still);
 * also started by setting fw_flags.calibrating, which is cleared when it is done. */
void robot_calibrate_gyros(void);

/* Conversions between a joint's angle and its servo's position units (0..1023, 512 centre,
 * 1024 steps over 300 degrees), honouring direction and offset; targets are clamped. */
uint16_t robot_rad_to_units(unsigned joint, float angle_rad);
float robot_units_to_rad(unsigned joint, uint16_t units);
/* A present load (bits 0-9 magnitude out of 1023, bit 10 set for the negative direction of the
 * servo) as a signed fraction of the servo's torque, in the joint's sign (direction honoured). */
float robot_load_fraction(unsigned joint, uint16_t raw);

#endif /* ROBOT_H */
