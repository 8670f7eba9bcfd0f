/*
 * attitude.h - gyro drift compensation: a complementary filter with the accelerometers.
 *
 * Per axis (roll, pitch) the tilt estimate integrates the bias-corrected gyro rate and is
 * pulled toward the accelerometers' tilt; the same error slowly corrects a gyro bias estimate
 *     angle += (rate - bias + kp (acc_angle - angle)) dt,   bias -= ki (acc_angle - angle) dt
 * (a PI complementary filter). The accelerometers are trusted only while their magnitude is
 * near 1 g, so walking jolts and falls do not teach the filter a false bias. The corrected
 * rate (rate - bias) is what balance uses: with it the PID's I term no longer integrates the
 * drift, as the thesis's outlook proposes. Switched off, the rate is only corrected by the
 * bias of the last calibration (sensor calibration command). When the accelerometers have
 * disagreed with the estimate by more than attitude.realign_deg for attitude.realign_ms while
 * the body was still (put down by hand), the estimate jumps to them.
 */
#ifndef ATTITUDE_H
#define ATTITUDE_H

#include <stdint.h>

typedef struct {
    uint8_t enabled;          /* parameter: drift compensation on */
    float kp;                 /* 1/s: pull toward the accelerometer tilt */
    float ki;                 /* 1/s^2: bias learning rate */
    float accel_gate_g;       /* trust the accelerometers within 1 g +- this */
    float roll, pitch;        /* rad, estimates */
    float acc_roll, acc_pitch;/* rad, from the accelerometers */
    float bias[3];            /* rad/s, current gyro bias estimate (x, y, z) */
    float calib_bias[3];      /* rad/s, from the last calibration */
    float rate[3];            /* rad/s, bias-corrected output */
    uint8_t accel_trusted;
    float bias_limit;         /* parameter: |bias - calib_bias| bound, rad/s */
    float realign_deg;        /* parameter: disagreement that makes the estimate jump, 0 off */
    float realign_ms;         /* parameter: how long it must last (body still, 1 g) */
    uint16_t realign_cycles;  /* cycles the disagreement has lasted */
    uint32_t realignments;    /* jumps since start */
    uint16_t calib_remaining; /* cycles left of a running calibration */
    uint16_t calib_count;
    float calib_sum[3];
    uint32_t calibrations;
} attitude_state_t;

extern attitude_state_t attitude_state;

/* Register the parameters (and set their defaults); returns how many were refused. */
unsigned attitude_register_params(void);
void attitude_reset(void);
/* Start averaging the raw gyro for `cycles` cycles (robot at rest): 0, or -1 if 0 cycles. */
int attitude_calibrate(uint16_t cycles);
/* One cycle with the raw (filtered) gyro rates and accelerations (g). */
void attitude_update(const float gyro[3], const float accel_g[3], float dt);

#endif /* ATTITUDE_H */
