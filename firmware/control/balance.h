/*
 * balance.h - balance control: one PID per corrected joint group on the filtered gyro rates.
 *
 * Groups: ankle pitch and roll, hip pitch and roll, shoulder pitch and roll. Each controller
 * has setpoint 0 (no rotation), error e = -rate, and
 *     u = Kp e + Ki E + Kd (e - e_prev) / dt,   E = integral of e (clamped: anti-windup),
 * added to its joints' targets. E is summed from the fused tilt's change, not from the rate:
 * E += -(tilt - tilt_prev). Without drift compensation the tilt is the integral of the rate,
 * so that is the same sum; with it, the accelerometers' pull keeps the tilt, and so E, from
 * wandering with the gyro's drift: what makes the I term usable (the thesis's outlook). Which joints get it depends on the support foot the active
 * motion module reports: both feet, all; one foot, that leg and both shoulders; none (fallen
 * or airborne), no correction, and the controllers are reset. Every term and output lives in
 * the group's struct, so the workbench can plot P, I and D separately. Standing on both feet,
 * balance also leans the body into a lasting side push, driven by the ankles' roll load
 * (lean.h; its state is lean_state).
 */
#ifndef BALANCE_H
#define BALANCE_H

#include <stdint.h>

#include "joints.h"

typedef enum {
    BALANCE_ANKLE_PITCH = 0,
    BALANCE_ANKLE_ROLL,
    BALANCE_HIP_PITCH,
    BALANCE_HIP_ROLL,
    BALANCE_SHOULDER_PITCH,
    BALANCE_SHOULDER_ROLL,
    BALANCE_GROUP_COUNT
} balance_group_t;

typedef struct {
    float kp, ki, kd;      /* parameters: rad per (rad/s), per rad, per (rad/s^2) */
    float i_limit;         /* |Ki E| bound, rad */
    float error;           /* e = -rate, rad/s */
    float prev_error;
    float integral;        /* E, rad */
    float p, i, d;         /* the three terms, rad */
    float output;          /* p + i + d, clamped to balance_output_limit */
    uint8_t active;        /* applied this cycle */
} balance_pid_t;

typedef struct {
    uint8_t enabled;
    uint8_t support;       /* support_foot_t used this cycle */
    float output_limit;    /* rad */
    float i_limit;         /* rad: the bound every controller's integral term gets */
    float fade_ms;         /* fade time of a leg's correction when the support changes */
    float leg_weight[2];   /* 0..1: share of the correction the left, right leg gets now */
    float tilt_prev[2];    /* rad: the fused roll, pitch of the last cycle (for E) */
    uint8_t tilt_valid;    /* tilt_prev holds a cycle's tilt (not after a reset) */
    balance_pid_t pid[BALANCE_GROUP_COUNT];
} balance_state_t;

extern balance_state_t balance_state;

/* Register the parameters (and set their defaults); returns how many were refused. */
unsigned balance_register_params(void);
void balance_reset(void);

/* One PID step with error e and the integral's increment di (e dt for a plain PID); returns
 * the output. */
float balance_pid_step(balance_pid_t *c, float error, float di, float dt, float limit);
void balance_pid_clear(balance_pid_t *c);

/* The inputs of one cycle: filtered, bias-corrected rates (rad/s) and the fused tilt (rad). */
typedef struct {
    float roll_rate, pitch_rate;
    float roll, pitch;
    float ankle_roll_load; /* both ankle rolls' loads summed: fractions of the servo's torque */
} balance_input_t;

/* One cycle: add the corrections the support foot calls for to targets. */
void balance_process(support_foot_t support, const balance_input_t *in, float *targets);

#endif /* BALANCE_H */
