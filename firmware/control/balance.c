/*
 * balance.c - the balance PIDs and the support-foot joint selection (see balance.h).
 *
 * Signs: a positive pitch rate (about +y, torso tipping forward) is countered by pitching the
 * ankles toward +pitch (toes down) and the hips back; the gains carry the sign, so a wrongly
 * mounted gyro is fixed by a parameter, not a rebuild.
 */
#include "balance.h"

#include <string.h>

#include "param.h"

#define BALANCE_DT 0.01f

balance_state_t balance_state;

#define B_F(v) {.f = (v)}
#define GAINS(grp, name, kp_def, kd_def)                                                              \
    {"balance." name ".kp", PARAM_F32, PARAM_FLAG_PERSISTENT, "s",                             \
     "Proportional gain: rad of correction per rad/s", B_F(-2), B_F(2), B_F(kp_def),              \
     &balance_state.pid[grp].kp},                                                              \
    {"balance." name ".ki", PARAM_F32, PARAM_FLAG_PERSISTENT, "",                              \
     "Integral gain: rad of correction per rad of accumulated tilt", B_F(-10), B_F(10), B_F(0),\
     &balance_state.pid[grp].ki},                                                              \
    {"balance." name ".kd", PARAM_F32, PARAM_FLAG_PERSISTENT, "s^2",                           \
     "Derivative gain: rad of correction per rad/s^2", B_F(-0.2f), B_F(0.2f), B_F(kd_def),         \
     &balance_state.pid[grp].kd}

static const param_def_t balance_params[] = {
    {"balance.enable", PARAM_BOOL, PARAM_FLAG_PERSISTENT, "", "Balance control on", {.u = 0},
     {.u = 1}, {.u = 1}, &balance_state.enabled},
    {"balance.output_limit", PARAM_F32, PARAM_FLAG_PERSISTENT, "rad",
     "Largest correction of any joint", B_F(0), B_F(0.5f), B_F(0.2f), &balance_state.output_limit},
    GAINS(BALANCE_ANKLE_PITCH, "ankle_pitch", 0.08f, 0.0f),
    GAINS(BALANCE_ANKLE_ROLL, "ankle_roll", 0.08f, 0.0f),
    GAINS(BALANCE_HIP_PITCH, "hip_pitch", 0.05f, 0.0f),
    GAINS(BALANCE_HIP_ROLL, "hip_roll", 0.05f, 0.0f),
    GAINS(BALANCE_SHOULDER_PITCH, "shoulder_pitch", 0.15f, 0.0f),
    GAINS(BALANCE_SHOULDER_ROLL, "shoulder_roll", 0.10f, 0.0f),
};

unsigned balance_register_params(void)
{
    unsigned refused = 0;
    size_t i;
    for (i = 0; i < sizeof balance_params / sizeof balance_params[0]; i++) {
        refused += param_register(&balance_params[i]) == PARAM_NO_ID;
    }
    return refused;
}

void balance_reset(void)
{
    unsigned g;
    for (g = 0; g < BALANCE_GROUP_COUNT; g++) {
        balance_pid_clear(&balance_state.pid[g]);
        balance_state.pid[g].i_limit = 0.1f;
    }
    balance_state.support = SUPPORT_NONE;
}

void balance_pid_clear(balance_pid_t *c)
{
    c->error = c->prev_error = c->integral = 0.0f;
    c->p = c->i = c->d = c->output = 0.0f;
    c->active = 0;
}

static float clampf(float v, float lo, float hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

float balance_pid_step(balance_pid_t *c, float error, float dt, float limit)
{
    if (error != error) {
        error = 0.0f; /* a NaN rate must not poison the integral for ever */
    }
    c->error = error;
    c->integral += error * dt;
    if (c->ki != 0.0f) {
        float bound = c->i_limit / (c->ki < 0.0f ? -c->ki : c->ki);
        c->integral = clampf(c->integral, -bound, bound);
    }
    c->p = c->kp * error;
    c->i = c->ki * c->integral;
    c->d = c->kd * (error - c->prev_error) / dt;
    c->prev_error = error;
    c->output = clampf(c->p + c->i + c->d, -limit, limit);
    c->active = 1;
    return c->output;
}

/* Which groups apply to a leg under this support. */
static int leg_corrected(support_foot_t support, int left)
{
    return support == SUPPORT_BOTH || (left ? support == SUPPORT_LEFT : support == SUPPORT_RIGHT);
}

void balance_process(support_foot_t support, float roll_rate, float pitch_rate, float *t)
{
    balance_state_t *b = &balance_state;
    unsigned g;
    b->support = (uint8_t)support;
    if (!b->enabled || support == SUPPORT_NONE) {
        for (g = 0; g < BALANCE_GROUP_COUNT; g++) {
            balance_pid_clear(&b->pid[g]);
        }
        return;
    }
    for (g = 0; g < BALANCE_GROUP_COUNT; g++) {
        int pitch = (g % 2u) == 0u;
        (void)balance_pid_step(&b->pid[g], pitch ? -pitch_rate : -roll_rate, BALANCE_DT,
                               b->output_limit);
    }
    if (leg_corrected(support, 1)) {
        t[JOINT_LEFT_ANKLE_PITCH] += b->pid[BALANCE_ANKLE_PITCH].output;
        t[JOINT_LEFT_ANKLE_ROLL] += b->pid[BALANCE_ANKLE_ROLL].output;
        t[JOINT_LEFT_HIP_PITCH] += b->pid[BALANCE_HIP_PITCH].output;
        t[JOINT_LEFT_HIP_ROLL] += b->pid[BALANCE_HIP_ROLL].output;
    }
    if (leg_corrected(support, 0)) {
        t[JOINT_RIGHT_ANKLE_PITCH] += b->pid[BALANCE_ANKLE_PITCH].output;
        t[JOINT_RIGHT_ANKLE_ROLL] += b->pid[BALANCE_ANKLE_ROLL].output;
        t[JOINT_RIGHT_HIP_PITCH] += b->pid[BALANCE_HIP_PITCH].output;
        t[JOINT_RIGHT_HIP_ROLL] += b->pid[BALANCE_HIP_ROLL].output;
    }
    /* Both shoulders in every supported case: the arms are the one lever that never lands. */
    t[JOINT_LEFT_SHOULDER_PITCH] += b->pid[BALANCE_SHOULDER_PITCH].output;
    t[JOINT_RIGHT_SHOULDER_PITCH] += b->pid[BALANCE_SHOULDER_PITCH].output;
    t[JOINT_LEFT_SHOULDER_ROLL] += b->pid[BALANCE_SHOULDER_ROLL].output;
    t[JOINT_RIGHT_SHOULDER_ROLL] += b->pid[BALANCE_SHOULDER_ROLL].output;
}
