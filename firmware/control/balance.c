/*
 * balance.c - the balance PIDs and the support-foot joint selection (see balance.h).
 *
 * Signs: each controller's error is -rate, and the gain carries the sign, so a wrongly mounted
 * gyro is fixed by a parameter, not a rebuild. On the simulated robot a positive roll rate
 * (about +x: tipping to the right) is countered by a positive ankle roll, which leans the legs
 * to the left, so the ankle roll gain is negative.
 */
#include "balance.h"

#include <string.h>

#include "lean.h"
#include "param.h"

#define BALANCE_DT 0.01f

balance_state_t balance_state;

#define P PARAM_FLAG_PERSISTENT
#define GAINS(grp, name, kp_def, ki_def, kd_def)                                               \
    PARAM_F32("balance." name ".kp", balance_state.pid[grp].kp, -2.0f, 2.0f, kp_def, P, "s",   \
              "Proportional gain: rad of correction per rad/s"),                               \
    PARAM_F32("balance." name ".ki", balance_state.pid[grp].ki, -10.0f, 10.0f, ki_def, P, "",  \
              "Integral gain: rad of correction per rad of accumulated tilt"),                 \
    PARAM_F32("balance." name ".kd", balance_state.pid[grp].kd, -0.2f, 0.2f, kd_def, P, "s^2", \
              "Derivative gain: rad of correction per rad/s^2")

static const param_def_t balance_params[] = {
    PARAM_BOOL("balance.enable", balance_state.enabled, 1, P, "Balance control on"),
    PARAM_F32("balance.output_limit", balance_state.output_limit, 0.0f, 0.5f, 0.5f, P, "rad",
              "Largest correction of any joint"),
    PARAM_F32("balance.fade_ms", balance_state.fade_ms, 10.0f, 1000.0f, 120.0f, P, "ms",
              "Time a leg's correction takes to fade in or out when the support foot changes"),
    PARAM_F32("balance.i_limit", balance_state.i_limit, 0.0f, 0.5f, 0.1f, P, "rad",
              "Largest integral term of any controller (anti-windup)"),
    /* Tuned on the simulated robot (tests/sim/test_motion_scenarios.py): the ankles' roll
     * damps the sway of walking and kicking (the zigzag falls without it); the ankles' pitch
     * halves the tuner's held-out cost (cost.py: 2.68 -> 1.64 at 0.03) and cuts the standing
     * robot's recovery from a push from behind (at 0.04, 11 N x 0.1 s: peak tilt 10.1 -> 7.5
     * degrees, recovery 1.9 -> 0.5 s); every scenario passes at 0.03 and 0.04, at 0.05 the
     * robot fell in reflex-false-alarms and at 0.06 in a kick, so 0.03 keeps a margin. Every
     * other group is 0: a hip roll correction of either sign made the standing robot fall
     * from side pushes it survives without one; shoulder roll gains large enough to matter
     * (-2) shook the torso so that the head reflex fired while walking; an ankle roll I term
     * leaned against the kick's deliberate weight shift and toppled it. */
    GAINS(BALANCE_ANKLE_PITCH, "ankle_pitch", 0.03f, 0.0f, 0.0f),
    GAINS(BALANCE_ANKLE_ROLL, "ankle_roll", -0.15f, 0.0f, 0.0f),
    GAINS(BALANCE_HIP_PITCH, "hip_pitch", 0.0f, 0.0f, 0.0f),
    GAINS(BALANCE_HIP_ROLL, "hip_roll", 0.0f, 0.0f, 0.0f),
    GAINS(BALANCE_SHOULDER_PITCH, "shoulder_pitch", 0.0f, 0.0f, 0.0f),
    GAINS(BALANCE_SHOULDER_ROLL, "shoulder_roll", 0.0f, 0.0f, 0.0f),
};
#undef P

unsigned balance_register_params(void)
{
    return PARAM_REGISTER_TABLE(balance_params) + lean_register_params();
}

void balance_reset(void)
{
    unsigned g;
    for (g = 0; g < BALANCE_GROUP_COUNT; g++) {
        balance_pid_clear(&balance_state.pid[g]);
    }
    balance_state.support = SUPPORT_NONE;
    balance_state.leg_weight[0] = balance_state.leg_weight[1] = 0.0f;
    balance_state.tilt_valid = 0;
    lean_reset();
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

float balance_pid_step(balance_pid_t *c, float error, float di, float dt, float limit)
{
    if (error != error) {
        error = 0.0f; /* a NaN rate must not poison the integral for ever */
    }
    if (di != di) {
        di = 0.0f;
    }
    c->error = error;
    c->integral += di;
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

/* The leg's four corrected joints get the outputs times its weight. The joint order of a leg
 * (joints.h) is hip yaw, hip roll, hip pitch, knee, ankle pitch, ankle roll. */
static void add_leg(float *t, unsigned hip_yaw, float weight)
{
    const balance_pid_t *pid = balance_state.pid;
    t[hip_yaw + 1u] += weight * pid[BALANCE_HIP_ROLL].output;
    t[hip_yaw + 2u] += weight * pid[BALANCE_HIP_PITCH].output;
    t[hip_yaw + 4u] += weight * pid[BALANCE_ANKLE_PITCH].output;
    t[hip_yaw + 5u] += weight * pid[BALANCE_ANKLE_ROLL].output;
}

/* The change of an angle from prev to now, across the +-pi seam the right way round. */
static float angle_change(float now, float prev)
{
    float d = now - prev;
    if (d > 3.1415927f) {
        d -= 6.2831853f;
    } else if (d < -3.1415927f) {
        d += 6.2831853f;
    }
    return d;
}

void balance_process(support_foot_t support, const balance_input_t *in, float *t)
{
    balance_state_t *b = &balance_state;
    float di[2]; /* the integral's increment: roll, pitch */
    unsigned g;
    b->support = (uint8_t)support;
    if (!b->enabled || support == SUPPORT_NONE) {
        for (g = 0; g < BALANCE_GROUP_COUNT; g++) {
            balance_pid_clear(&b->pid[g]);
        }
        b->tilt_valid = 0;
        lean_reset();
        return;
    }
    di[0] = b->tilt_valid ? -angle_change(in->roll, b->tilt_prev[0]) : 0.0f;
    di[1] = b->tilt_valid ? -angle_change(in->pitch, b->tilt_prev[1]) : 0.0f;
    b->tilt_prev[0] = in->roll;
    b->tilt_prev[1] = in->pitch;
    b->tilt_valid = 1;
    for (g = 0; g < BALANCE_GROUP_COUNT; g++) {
        int pitch = (g % 2u) == 0u;
        b->pid[g].i_limit = b->i_limit;
        (void)balance_pid_step(&b->pid[g], pitch ? -in->pitch_rate : -in->roll_rate,
                               di[pitch ? 1 : 0], BALANCE_DT, b->output_limit);
    }
    /* A leg's share of the correction fades in and out when the support foot changes: the
     * walk switches support every step, and a correction that appeared or vanished in one
     * cycle would be a step in the joint target (an acceleration spike at every step). */
    for (g = 0; g < 2u; g++) {
        float want = leg_corrected(support, g == 0u) ? 1.0f : 0.0f;
        float rate = b->fade_ms > 0.0f ? BALANCE_DT * 1000.0f / b->fade_ms : 1.0f;
        float *w = &b->leg_weight[g];
        *w = *w < want ? (*w + rate > want ? want : *w + rate)
                       : (*w - rate < want ? want : *w - rate);
    }
    {
        /* The lean once both legs carry their whole correction: standing, not the moments of
         * double support in a walk. */
        int standing = support == SUPPORT_BOTH && b->leg_weight[0] >= 1.0f &&
                       b->leg_weight[1] >= 1.0f;
        float sway = lean_step(in->ankle_roll_load, in->roll_rate, standing);
        t[JOINT_LEFT_HIP_ROLL] -= sway;
        t[JOINT_RIGHT_HIP_ROLL] -= sway;
        t[JOINT_LEFT_ANKLE_ROLL] += sway;
        t[JOINT_RIGHT_ANKLE_ROLL] += sway;
    }
    add_leg(t, JOINT_LEFT_HIP_YAW, b->leg_weight[0]);
    add_leg(t, JOINT_RIGHT_HIP_YAW, b->leg_weight[1]);
    /* Both shoulders in every supported case: the arms are the one lever that never lands. */
    t[JOINT_LEFT_SHOULDER_PITCH] += b->pid[BALANCE_SHOULDER_PITCH].output;
    t[JOINT_RIGHT_SHOULDER_PITCH] += b->pid[BALANCE_SHOULDER_PITCH].output;
    t[JOINT_LEFT_SHOULDER_ROLL] += b->pid[BALANCE_SHOULDER_ROLL].output;
    t[JOINT_RIGHT_SHOULDER_ROLL] += b->pid[BALANCE_SHOULDER_ROLL].output;
}
