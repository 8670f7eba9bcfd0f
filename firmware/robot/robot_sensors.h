/*
 * robot_sensors.h - internal to the robot layer: ADC acquisition with the low-pass filter,
 * conversion to physical units and the gyro bias calibration (see robot_sensors.c).
 */
#ifndef ROBOT_SENSORS_H
#define ROBOT_SENSORS_H

#include "fw_platform.h"

void robot_sensors_register_params(void);
void robot_sensors_init(void);
void robot_sensors_sample(void);
void robot_sensors_update(void);
void robot_sensors_start_calibration(void);

#endif /* ROBOT_SENSORS_H */
