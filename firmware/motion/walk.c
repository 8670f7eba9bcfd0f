/*
 * walk.c - the Walk module (see walk.h).
 *
 * Per cycle: blend the parameter sets, rate-limit the speed, advance the gait phase, move each
 * foot (table look-ups and a few multiply-adds), sway the hips from the ZMP table, then two
 * leg IKs. The ZMP table (cosh, so exponentials) is rebuilt only at a step change and only when
 * the step time moved, because exponentials are expensive in the Cortex-M's soft float; at a
 * step change the table's value is 0 whatever its shape, so the rebuild cannot make the hips jump.
 */
#include "walk.h"

#include <math.h>
#include <string.h>

#include "param.h"

#define MM 0.001f
#define DEG 0.0174532925f
#define G 9.81f

walk_state_t walk_state;
walk_set_t walk_set_x;
walk_set_t walk_set_y;
float walk_swing_table[WALK_TABLE_SIZE];
float walk_swing_slope_table[WALK_TABLE_SIZE];
float walk_lift_table[WALK_TABLE_SIZE];
float walk_zmp_table[WALK_TABLE_SIZE];

/* Stance and smoothing, shared by both sets. */
static float walk_hip_height_mm;
static float walk_com_height_mm;
static float walk_hip_width_mm;
static float walk_x_offset_mm;
static float walk_blend_steps;
static float walk_speed_steps;
static float walk_leg_segment_mm;

#define P PARAM_FLAG_PERSISTENT
/* The eleven parameters of one set; F makes a float of every integer literal. */
#define F(v) ((float)(v))
#define SET_PARAMS(set, pre, tps, len, wid, yaw)                                               \
    PARAM_F32("walk." pre ".time_per_step", set.time_per_step, 150.0f, 1000.0f, F(tps), P,    \
              "ms", "timePerStep: duration of one step"),                                      \
    PARAM_F32("walk." pre ".time_foot_has_been_down", set.time_foot_has_been_down, 0.0f,      \
              200.0f, 25.0f, P, "ms",                                                          \
              "timeFootHasBeenDown: double support at the start of a step"),                   \
    PARAM_F32("walk." pre ".time_foot_stays_down", set.time_foot_stays_down, 0.0f, 200.0f,    \
              25.0f, P, "ms", "timeFootStaysDown: double support at the end of a step"),       \
    PARAM_F32("walk." pre ".step_length", set.step_length, 0.0f, 80.0f, F(len), P, "mm",      \
              "stepLength: largest forward step of the body"),                                 \
    PARAM_F32("walk." pre ".step_width", set.step_width, 0.0f, 50.0f, F(wid), P, "mm",        \
              "stepWidth: largest sideways step of the body"),                                 \
    PARAM_F32("walk." pre ".step_height", set.step_height, 0.0f, 60.0f, 25.0f, P, "mm",       \
              "stepHeight: lift of the swing foot"),                                           \
    PARAM_F32("walk." pre ".step_yaw", set.step_yaw, 0.0f, 30.0f, F(yaw), P, "deg",           \
              "stepYaw: largest turn per step"),                                               \
    PARAM_F32("walk." pre ".hip_side_amplitude", set.hip_side_amplitude, 0.0f, 100.0f, 55.0f, \
              P, "mm", "hipSideAmplitude: lateral ZMP offset of the sway"),                    \
    PARAM_F32("walk." pre ".foot_side_amplitude", set.foot_side_amplitude, 0.0f, 30.0f, 5.0f, \
              P, "mm", "footSideAmplitude: outward excursion of the swing foot"),              \
    PARAM_F32("walk." pre ".foot_side_offset", set.foot_side_offset, -20.0f, 40.0f, 8.0f, P,  \
              "mm", "footSideOffset: feet this much further out than the hips"),               \
    PARAM_F32("walk." pre ".forward_backward_discrepancy", set.forward_backward_discrepancy,  \
              0.0f, 1.0f, 0.7f, P, "",                                                         \
              "forwardBackwardDiscrepancy: largest backward step as a share of stepLength")

static const param_def_t walk_params[] = {
    SET_PARAMS(walk_set_x, "x", 300, 45, 20, 12),
    SET_PARAMS(walk_set_y, "y", 300, 20, 30, 10),
    PARAM_F32("walk.hip_height", walk_hip_height_mm, 150.0f, 219.0f, 205.0f, P, "mm",
              "Hip joint to ankle joint height while walking"),
    PARAM_F32("walk.com_height", walk_com_height_mm, 100.0f, 400.0f, 250.0f, P, "mm",
              "Centre of mass height h of the ZMP model"),
    PARAM_F32("walk.hip_width", walk_hip_width_mm, 20.0f, 80.0f, 45.0f, P, "mm",
              "Lateral distance of each hip joint from the centre"),
    PARAM_F32("walk.x_offset", walk_x_offset_mm, -40.0f, 40.0f, 0.0f, P, "mm",
              "Feet this far ahead of the hips (leans the body back)"),
    PARAM_F32("walk.blend_steps", walk_blend_steps, 1.0f, 20.0f, 3.0f, P, "steps",
              "Steps over which a new parameter blend takes effect"),
    PARAM_F32("walk.speed_steps", walk_speed_steps, 1.0f, 20.0f, 4.0f, P, "steps",
              "Steps from standstill to full speed"),
    PARAM_F32("walk.leg_segment", walk_leg_segment_mm, 50.0f, 300.0f, 110.0f, P, "mm",
              "Thigh and shank length of the leg IK"),
};
#undef P
#undef F
#define WALK_PARAM_COUNT (sizeof walk_params / sizeof walk_params[0])

unsigned walk_register_params(void)
{
    return param_register_table(walk_params, WALK_PARAM_COUNT);
}

float walk_table(const float *table, float u)
{
    float pos;
    unsigned i;
    if (!(u > 0.0f)) {
        return table[0];
    }
    if (u >= 1.0f) {
        return table[WALK_TABLE_SIZE - 1u];
    }
    pos = u * (float)(WALK_TABLE_SIZE - 1u);
    i = (unsigned)pos;
    return table[i] + (table[i + 1u] - table[i]) * (pos - (float)i);
}

static void build_zmp_table(float kt)
{
    unsigned i;
    float ch = coshf(0.5f * kt);
    for (i = 0; i < WALK_TABLE_SIZE; i++) {
        float tau = (float)i / (float)(WALK_TABLE_SIZE - 1u) - 0.5f;
        /* (y - y_zmp)/(-y_zmp) = cosh(kt)/cosh(kT/2): normalised COM offset toward the foot. */
        walk_zmp_table[i] = 1.0f - coshf(kt * tau) / ch;
    }
    walk_zmp_table[0] = 0.0f;
    walk_zmp_table[WALK_TABLE_SIZE - 1u] = 0.0f;
    walk_state.table_kt = kt;
}

static void build_static_tables(void)
{
    unsigned i;
    for (i = 0; i < WALK_TABLE_SIZE; i++) {
        float u = (float)i / (float)(WALK_TABLE_SIZE - 1u);
        float u2 = u * u;
        float u3 = u2 * u;
        /* Swing progress (quintic Hermite basis): 0 -> 1 with zero speed and zero
         * acceleration at both ends ... */
        walk_swing_table[i] = u3 * (10.0f - 15.0f * u + 6.0f * u2);
        /* ... plus this shape (unit slope, zero value and curvature at both ends), scaled by the
         * support speed, so the foot leaves and lands with the speed it has while supporting:
         * no step in velocity or acceleration. */
        walk_swing_slope_table[i] = u - 10.0f * u3 + 15.0f * u3 * u - 6.0f * u3 * u2;
        /* Lift 64 u^3 (1 - u)^3: height 1 at mid-swing, zero speed and acceleration at the ends. */
        walk_lift_table[i] = 64.0f * u3 * (1.0f - u) * (1.0f - u) * (1.0f - u);
    }
}

static float k_times_step_time(float time_per_step_ms)
{
    return sqrtf(G / (walk_com_height_mm * MM)) * time_per_step_ms * 0.001f;
}

void walk_reset(void)
{
    memset(&walk_state, 0, sizeof walk_state);
    walk_state.eff = walk_set_x;
    walk_state.settled = 1;
    walk_state.support = SUPPORT_BOTH;
    build_static_tables();
    build_zmp_table(k_times_step_time(walk_state.eff.time_per_step));
}

static float clampf(float v, float lo, float hi)
{
    return v < lo ? lo : (v > hi ? hi : v);
}

static float absf(float v)
{
    return v < 0.0f ? -v : v;
}

/* Move v toward target by at most step. */
static float approach(float v, float target, float step)
{
    if (v < target - step) {
        return v + step;
    }
    if (v > target + step) {
        return v - step;
    }
    return target;
}

void walk_set_velocity(float vx, float vy, float vyaw)
{
    /* NaN compares false everywhere: it would pass clamps, so it becomes 0 here. */
    walk_state.cmd_vx = (vx == vx) ? clampf(vx, -1.0f, 1.0f) : 0.0f;
    walk_state.cmd_vy = (vy == vy) ? clampf(vy, -1.0f, 1.0f) : 0.0f;
    walk_state.cmd_vyaw = (vyaw == vyaw) ? clampf(vyaw, -4.0f, 4.0f) : 0.0f;
    walk_state.stop_requested = 0;
}

void walk_stop(void)
{
    walk_state.cmd_vx = walk_state.cmd_vy = walk_state.cmd_vyaw = 0.0f;
    walk_state.stop_requested = 1;
}

static void blend_sets(float wy, float rate)
{
    const float *a = &walk_set_x.time_per_step;
    const float *b = &walk_set_y.time_per_step;
    float *e = &walk_state.eff.time_per_step;
    unsigned i;
    for (i = 0; i < sizeof(walk_set_t) / sizeof(float); i++) {
        float target = a[i] + (b[i] - a[i]) * wy;
        e[i] += (target - e[i]) * rate;
    }
}

/* Share of the gait period a foot swings (w) and where its swing starts (a). */
static void swing_window(float *a, float *w)
{
    const walk_set_t *s = &walk_state.eff;
    float period = 2.0f * s->time_per_step;
    *a = s->time_foot_has_been_down / period;
    *w = 0.5f - *a - s->time_foot_stays_down / period;
    if (*w < 0.1f) {
        *w = 0.1f;
        *a = 0.5f - *w - s->time_foot_stays_down / period;
        if (*a < 0.0f) {
            *a = 0.0f;
        }
    }
}

/* Update the speed command into per-step motion, rate-limited. */
static void update_speed(float w, float period_s)
{
    walk_state_t *st = &walk_state;
    const walk_set_t *s = &st->eff;
    float step_s = 0.5f * period_s;
    float cycles = walk_speed_steps * step_s / MOTION_DT_S;
    float max_fwd = s->step_length * MM;
    float max_back = max_fwd * s->forward_backward_discrepancy;
    float max_side = s->step_width * MM;
    float max_yaw = s->step_yaw * DEG;
    /* Half the stride for the commanded speed: a supporting foot moves back by 2 d over the
     * share 1 - w of the period (see move_foot), so the body moves d / ((1 - w) step_s). */
    float dx = clampf(st->cmd_vx * step_s * (1.0f - w), -max_back, max_fwd);
    float dy = clampf(st->cmd_vy * step_s * (1.0f - w), -max_side, max_side);
    float dyaw = clampf(st->cmd_vyaw * step_s * (1.0f - w), -max_yaw, max_yaw);
    if (st->amplitude < 1.0f) {
        /* No steps before the sway has built up: the feet cannot leave the ground yet. */
        dx = dy = dyaw = 0.0f;
    }
    st->step_dx = approach(st->step_dx, dx, max_fwd / cycles);
    st->step_dy = approach(st->step_dy, dy, max_side / cycles);
    st->step_dyaw = approach(st->step_dyaw, dyaw, max_yaw / cycles);
}

/* One foot: s is its own phase (its swing lies in [a, a + w)), ds the phase advance. */
static void move_foot(walk_foot_t *f, float s, float ds, float a, float w, float outward)
{
    const walk_state_t *st = &walk_state;
    const walk_set_t *e = &st->eff;
    if (s >= a && s < a + w) {
        float u = (s - a) / w;
        float g = walk_table(walk_swing_table, u);
        float m = -walk_table(walk_swing_slope_table, u) * 2.0f * w / (1.0f - w);
        float h = walk_table(walk_lift_table, u);
        if (!f->swinging) {
            f->swinging = 1;
            f->x0 = f->x;
            f->y0 = f->y;
            f->yaw0 = f->yaw;
        }
        /* Land half a stride ahead: the stride is twice the body's motion per step. */
        f->x = f->x0 + (st->step_dx - f->x0) * g + st->step_dx * m;
        f->y = f->y0 + (st->step_dy - f->y0) * g + st->step_dy * m + outward * e->foot_side_amplitude * MM * h *
                                                       st->amplitude;
        f->yaw = f->yaw0 + (st->step_dyaw - f->yaw0) * g + st->step_dyaw * m;
        f->lift = e->step_height * MM * h * st->amplitude;
    } else {
        float back = 2.0f * ds / (1.0f - w);
        if (f->swinging) {
            f->swinging = 0;
            f->x = st->step_dx;
            f->y = st->step_dy;
            f->yaw = st->step_dyaw;
        }
        f->x -= st->step_dx * back;
        f->y -= st->step_dy * back;
        f->yaw -= st->step_dyaw * back;
        f->lift = 0.0f;
    }
}

static int feet_home(void)
{
    const float eps = 0.0005f;
    unsigned i;
    for (i = 0; i < 2u; i++) {
        const walk_foot_t *f = &walk_state.foot[i];
        if (absf(f->x) > eps || absf(f->y) > eps || absf(f->yaw) > 0.005f) {
            return 0;
        }
    }
    return absf(walk_state.step_dx) < 1e-5f && absf(walk_state.step_dy) < 1e-5f &&
           absf(walk_state.step_dyaw) < 1e-5f;
}

static void legs_to_targets(float *t)
{
    walk_state_t *st = &walk_state;
    const walk_set_t *e = &st->eff;
    float segment = walk_leg_segment_mm * MM;
    unsigned i;
    for (i = 0; i < 2u; i++) {
        const walk_foot_t *f = &st->foot[i];
        float side = i == 0u ? 1.0f : -1.0f;
        float y_centre = side * (walk_hip_width_mm + e->foot_side_offset) * MM;
        ik_leg_t leg;
        ik_foot_t *p = &st->target[i];
        /* Turning moves the feet around the body's centre, not about their own ankles. */
        p->x = walk_x_offset_mm * MM + f->x - y_centre * f->yaw;
        p->y = side * e->foot_side_offset * MM + f->y - st->sway;
        p->z = -walk_hip_height_mm * MM + f->lift;
        p->yaw = f->yaw;
        st->ik_flags[i] = ik_leg(p, segment, &leg);
        {
            unsigned base = i == 0u ? JOINT_LEFT_HIP_YAW : JOINT_RIGHT_HIP_YAW;
            t[base + 0u] = leg.hip_yaw;
            t[base + 1u] = leg.hip_roll;
            t[base + 2u] = leg.hip_pitch;
            t[base + 3u] = leg.knee_pitch;
            t[base + 4u] = leg.ankle_pitch;
            t[base + 5u] = leg.ankle_roll;
        }
    }
}

static void walk_init(const float *current)
{
    /* The velocity usually arrives with the request, before the module becomes active. */
    float vx = walk_state.cmd_vx, vy = walk_state.cmd_vy, vyaw = walk_state.cmd_vyaw;
    walk_reset();
    walk_state.cmd_vx = vx;
    walk_state.cmd_vy = vy;
    walk_state.cmd_vyaw = vyaw;
    memcpy(walk_state.prepare_from, current, sizeof walk_state.prepare_from);
    walk_state.phase = WALK_PREPARE;
}

static void walk_process(motion_frame_t *frame)
{
    walk_state_t *st = &walk_state;
    float wy, sum, a, w, period_s, ds, step_u, zmp;
    int moving_wanted;
    unsigned i;

    sum = absf(st->cmd_vx) + absf(st->cmd_vy);
    wy = sum > 1e-4f ? absf(st->cmd_vy) / sum : st->direction_y;
    st->direction_y = wy;
    period_s = 2.0f * st->eff.time_per_step * 0.001f;
    blend_sets(wy, MOTION_DT_S / (walk_blend_steps * 0.5f * period_s));
    swing_window(&a, &w);
    period_s = 2.0f * st->eff.time_per_step * 0.001f;
    update_speed(w, period_s);

    moving_wanted = !st->stop_requested &&
                    (absf(st->cmd_vx) + absf(st->cmd_vy) + absf(st->cmd_vyaw) > 1e-4f);
    if (st->phase == WALK_PREPARE) {
        st->prepare += MOTION_DT_S / 0.5f;
        if (st->prepare >= 1.0f) {
            st->prepare = 1.0f;
            st->phase = WALK_STANDING;
        }
    } else if (moving_wanted || !st->settled) {
        st->amplitude = approach(st->amplitude, 1.0f, 2.0f * MOTION_DT_S / period_s);
        st->phase = st->amplitude < 1.0f ? WALK_STARTING : WALK_WALKING;
    } else {
        st->amplitude = approach(st->amplitude, 0.0f, 2.0f * MOTION_DT_S / period_s);
        st->phase = st->amplitude > 0.0f ? WALK_STOPPING : WALK_STANDING;
    }

    if (st->phase == WALK_STANDING || st->phase == WALK_PREPARE) {
        st->gait_phase = 0.0f;
        st->sway = 0.0f;
        st->amplitude = 0.0f;
    } else {
        float before = st->gait_phase;
        ds = MOTION_DT_S / period_s;
        st->gait_phase += ds;
        if (st->gait_phase >= 1.0f) {
            st->gait_phase -= 1.0f;
        }
        if ((before < 0.5f) != (st->gait_phase < 0.5f)) {
            st->steps++;
            {
                float kt = k_times_step_time(st->eff.time_per_step);
                if (absf(kt - st->table_kt) > 1e-3f) {
                    build_zmp_table(kt);
                }
            }
        }
        move_foot(&st->foot[0], st->gait_phase, ds, a, w, 1.0f);
        move_foot(&st->foot[1], st->gait_phase >= 0.5f ? st->gait_phase - 0.5f
                                                       : st->gait_phase + 0.5f,
                  ds, a, w, -1.0f);
        /* First half: left swings, the right foot supports, the hips go right (negative). */
        step_u = st->gait_phase < 0.5f ? 2.0f * st->gait_phase : 2.0f * st->gait_phase - 1.0f;
        zmp = walk_table(walk_zmp_table, step_u) * st->eff.hip_side_amplitude * MM * st->amplitude;
        st->sway = st->gait_phase < 0.5f ? -zmp : zmp;
    }
    /* Judged in double support only: a swinging foot is away from home by design. */
    if (!st->foot[0].swinging && !st->foot[1].swinging) {
        st->settled = (uint8_t)feet_home();
    }
    legs_to_targets(frame->targets);
    if (st->phase == WALK_PREPARE) {
        for (i = 0; i < JOINT_COUNT; i++) {
            if (i != JOINT_HEAD_PAN && i != JOINT_HEAD_TILT) {
                frame->targets[i] = st->prepare_from[i] +
                                    (frame->targets[i] - st->prepare_from[i]) * st->prepare;
            }
        }
    }
    if (st->phase == WALK_STANDING || st->phase == WALK_PREPARE) {
        st->support = SUPPORT_BOTH;
    } else if (st->foot[0].swinging && st->foot[0].lift > 0.0f) {
        st->support = SUPPORT_RIGHT;
    } else if (st->foot[1].swinging && st->foot[1].lift > 0.0f) {
        st->support = SUPPORT_LEFT;
    } else {
        st->support = SUPPORT_BOTH;
    }
    frame->support = (support_foot_t)st->support;
}

static void walk_request_stop(void)
{
    walk_stop();
}

static int walk_stable(void)
{
    return walk_state.phase == WALK_STANDING;
}

const motion_module_t walk_module = {"walk", walk_init, walk_process, walk_request_stop,
                                     walk_stable};
