/*
 * ik.c - leg inverse and forward kinematics (see ik.h).
 *
 * The order of the thesis: undo the hip yaw, take the hip roll from the lateral plane, then
 * solve the remaining two-link planar problem with alpha (direction to the ankle) and beta
 * (half the knee bend, from the law of cosines for equal links). About 4 trigonometric calls,
 * 2 square roots and 20 multiply-adds per leg.
 */
#include "ik.h"

#include <math.h>

static float clampf(float v, float lo, float hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

static int finite3(const ik_foot_t *f)
{
    /* x - x is 0 for finite x and NaN for NaN or infinity: portable without isfinite tricks. */
    return (f->x - f->x) == 0.0f && (f->y - f->y) == 0.0f && (f->z - f->z) == 0.0f &&
           (f->yaw - f->yaw) == 0.0f;
}

uint8_t ik_leg(const ik_foot_t *foot, float segment, ik_leg_t *out)
{
    uint8_t flags = 0;
    float yaw, c, s, x2, y2, zd, roll, z3, d, alpha, beta, dmax, dmin;

    if (!finite3(foot) || !(segment > 0.0f)) {
        out->hip_yaw = out->hip_roll = out->hip_pitch = 0.0f;
        out->knee_pitch = out->ankle_pitch = out->ankle_roll = 0.0f;
        return IK_BAD_INPUT;
    }
    yaw = foot->yaw;
    if (yaw > IK_YAW_MAX || yaw < -IK_YAW_MAX) {
        yaw = clampf(yaw, -IK_YAW_MAX, IK_YAW_MAX);
        flags |= IK_CLAMPED_YAW;
    }
    c = cosf(yaw);
    s = sinf(yaw);
    /* Into the yawed frame: rotate the target by -yaw. */
    x2 = c * foot->x + s * foot->y;
    y2 = -s * foot->x + c * foot->y;
    zd = -foot->z; /* downward distance */

    roll = atan2f(y2, zd);
    if (roll > IK_ROLL_MAX || roll < -IK_ROLL_MAX) {
        roll = clampf(roll, -IK_ROLL_MAX, IK_ROLL_MAX);
        flags |= IK_CLAMPED_ROLL;
    }
    /* Length of the leg's projection into its pitch plane (the plane the roll tilts). */
    z3 = sqrtf(y2 * y2 + zd * zd);
    if (flags & IK_CLAMPED_ROLL) {
        /* Keep the target's height as far as the clamped roll allows. */
        z3 = zd > 0.0f ? zd / cosf(roll) : 0.0f;
    }
    d = sqrtf(z3 * z3 + x2 * x2);
    alpha = atan2f(x2, z3);
    dmax = 2.0f * segment;
    dmin = dmax * cosf(IK_BETA_MAX);
    if (d >= dmax) {
        if (d > dmax * 1.0001f) {
            flags |= IK_CLAMPED_FAR;
        }
        beta = 0.0f;
    } else if (d < dmin) {
        flags |= IK_CLAMPED_NEAR;
        beta = IK_BETA_MAX;
    } else {
        beta = acosf(d / dmax);
    }
    out->hip_yaw = yaw;
    out->hip_roll = roll;
    out->hip_pitch = alpha + beta;
    out->knee_pitch = -2.0f * beta;
    out->ankle_pitch = -alpha + beta;
    out->ankle_roll = -roll;
    return flags;
}

void ik_forward(const ik_leg_t *leg, float segment, ik_foot_t *out)
{
    float h = leg->hip_pitch;
    float hk = leg->hip_pitch + leg->knee_pitch;
    float x3 = segment * (sinf(h) + sinf(hk));
    float z3 = segment * (cosf(h) + cosf(hk));
    float y2 = z3 * sinf(leg->hip_roll);
    float zd = z3 * cosf(leg->hip_roll);
    float c = cosf(leg->hip_yaw);
    float s = sinf(leg->hip_yaw);
    out->x = c * x3 - s * y2;
    out->y = s * x3 + c * y2;
    out->z = -zd;
    out->yaw = leg->hip_yaw;
}
