/*
 * attitude.c - the complementary filter and gyro calibration (see attitude.h).
 * Per cycle: two atan2, one sqrt and about 30 multiply-adds.
 */
#include "attitude.h"

#include <math.h>
#include <string.h>

#include "param.h"

attitude_state_t attitude_state;

#define P PARAM_FLAG_PERSISTENT

static const param_def_t attitude_params[] = {
    PARAM_BOOL("attitude.drift_compensation", attitude_state.enabled, 1, P,
               "Estimate the gyro bias from the accelerometers (complementary filter)"),
    PARAM_F32("attitude.kp", attitude_state.kp, 0.0f, 20.0f, 1.0f, P, "1/s",
              "Complementary filter: pull of the tilt estimate toward the accelerometers"),
    PARAM_F32("attitude.ki", attitude_state.ki, 0.0f, 5.0f, 0.2f, P, "1/s^2",
              "Complementary filter: gyro bias learning rate"),
    PARAM_F32("attitude.accel_gate", attitude_state.accel_gate_g, 0.01f, 1.0f, 0.15f, P, "g",
              "Use the accelerometers only while their magnitude is within 1 g +- this"),
    PARAM_F32("attitude.bias_limit", attitude_state.bias_limit, 0.0f, 1.0f, 0.1f, P, "rad/s",
              "Largest learned gyro bias, beyond the calibrated one"),
    PARAM_F32("attitude.realign_deg", attitude_state.realign_deg, 0.0f, 90.0f, 25.0f, P, "deg",
              "Jump to the accelerometers' tilt when it differs by more than this while still "
              "(0 off)"),
    PARAM_F32("attitude.realign_ms", attitude_state.realign_ms, 10.0f, 5000.0f, 300.0f, P, "ms",
              "How long the difference must last before the jump"),
};
#undef P

unsigned attitude_register_params(void)
{
    return PARAM_REGISTER_TABLE(attitude_params);
}

void attitude_reset(void)
{
    attitude_state_t *a = &attitude_state;
    a->roll = a->pitch = a->acc_roll = a->acc_pitch = 0.0f;
    memset(a->bias, 0, sizeof a->bias);
    memset(a->calib_bias, 0, sizeof a->calib_bias);
    memset(a->rate, 0, sizeof a->rate);
    memset(a->calib_sum, 0, sizeof a->calib_sum);
    a->accel_trusted = 0;
    a->calib_remaining = 0;
    a->calib_count = 0;
    a->realign_cycles = 0;
}

int attitude_calibrate(uint16_t cycles)
{
    if (cycles == 0u) {
        return -1;
    }
    memset(attitude_state.calib_sum, 0, sizeof attitude_state.calib_sum);
    attitude_state.calib_count = 0;
    attitude_state.calib_remaining = cycles;
    return 0;
}

/* An angle into [-pi, pi]: tumbling must not wind the estimate up past a full turn. */
static float wrap_pi(float v)
{
    const float two_pi = 6.2831853f;
    while (v > 3.1415927f) {
        v -= two_pi;
    }
    while (v < -3.1415927f) {
        v += two_pi;
    }
    return v;
}

static int finite_f(float v)
{
    return (v - v) == 0.0f;
}

void attitude_update(const float gyro[3], const float acc[3], float dt)
{
    attitude_state_t *a = &attitude_state;
    unsigned i;
    float mag2;
    for (i = 0; i < 3u; i++) {
        if (!finite_f(gyro[i]) || !finite_f(acc[i])) {
            return; /* keep the last estimate rather than learn from garbage */
        }
    }
    if (a->calib_remaining > 0u) {
        for (i = 0; i < 3u; i++) {
            a->calib_sum[i] += gyro[i];
        }
        a->calib_count++;
        if (--a->calib_remaining == 0u) {
            for (i = 0; i < 3u; i++) {
                a->calib_bias[i] = a->calib_sum[i] / (float)a->calib_count;
                a->bias[i] = a->calib_bias[i];
            }
            a->calibrations++;
        }
    }
    mag2 = acc[0] * acc[0] + acc[1] * acc[1] + acc[2] * acc[2];
    {
        float lo = 1.0f - a->accel_gate_g;
        float hi = 1.0f + a->accel_gate_g;
        a->accel_trusted = (uint8_t)(lo > 0.0f && mag2 > lo * lo && mag2 < hi * hi);
    }
    a->acc_roll = atan2f(acc[1], acc[2]);
    a->acc_pitch = atan2f(-acc[0], sqrtf(acc[1] * acc[1] + acc[2] * acc[2]));
    {
        /* Put down by hand (or a fall the estimate lost): the accelerometers have disagreed
         * by more than realign_deg for realign_ms while the body was still. Then the estimate
         * jumps to them, and the bias learns nothing from the jump: the PI filter would
         * take seconds to converge, teaching itself a false bias on the way. */
        float dr = wrap_pi(a->acc_roll - a->roll), dp = wrap_pi(a->acc_pitch - a->pitch);
        float lim = a->realign_deg * 0.0174532925f;
        /* Judged against the calibrated bias: the learned one is suspect exactly when the
         * estimate was lost. */
        float still = fabsf(gyro[0] - a->calib_bias[0]) + fabsf(gyro[1] - a->calib_bias[1]);
        if (a->accel_trusted && lim > 0.0f && still < 0.3f &&
            (fabsf(dr) > lim || fabsf(dp) > lim)) {
            a->realign_cycles = (uint16_t)(a->realign_cycles + 1u);
        } else {
            a->realign_cycles = 0;
        }
        /* (0.01 ms of slack: 30 x 0.01 s is 299.99997 ms in float) */
        if (a->realign_cycles > 0u &&
            (float)a->realign_cycles * dt * 1000.0f >= a->realign_ms - 0.01f) {
            a->roll = a->acc_roll;
            a->pitch = a->acc_pitch;
            memcpy(a->bias, a->calib_bias, sizeof a->bias);
            a->realign_cycles = 0;
            a->realignments++;
        }
    }
    if (a->enabled) {
        float er = a->accel_trusted ? wrap_pi(a->acc_roll - a->roll) : 0.0f;
        float ep = a->accel_trusted ? wrap_pi(a->acc_pitch - a->pitch) : 0.0f;
        a->bias[0] -= a->ki * er * dt;
        a->bias[1] -= a->ki * ep * dt;
        /* A real gyro's zero-rate level moves by a fraction of a degree per second; a larger
         * estimate was learned from motion (a fall, a lift), not from drift. */
        for (i = 0; i < 2u; i++) {
            float lo = a->calib_bias[i] - a->bias_limit, hi = a->calib_bias[i] + a->bias_limit;
            a->bias[i] = a->bias[i] < lo ? lo : (a->bias[i] > hi ? hi : a->bias[i]);
        }
        a->roll = wrap_pi(a->roll + (gyro[0] - a->bias[0] + a->kp * er) * dt);
        a->pitch = wrap_pi(a->pitch + (gyro[1] - a->bias[1] + a->kp * ep) * dt);
    } else {
        memcpy(a->bias, a->calib_bias, sizeof a->bias);
        a->roll = wrap_pi(a->roll + (gyro[0] - a->bias[0]) * dt);
        a->pitch = wrap_pi(a->pitch + (gyro[1] - a->bias[1]) * dt);
    }
    for (i = 0; i < 3u; i++) {
        a->rate[i] = gyro[i] - a->bias[i];
    }
}
