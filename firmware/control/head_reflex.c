/*
 * head_reflex.c - the head reflex (see head_reflex.h). One sqrt and one atan2 per cycle.
 */
#include "head_reflex.h"

#include <math.h>

#include "param.h"
#include "joints.h"

#define RAD_PER_DEG 0.0174532925f
#define DEG_PER_RAD 57.2957795f

head_reflex_state_t head_reflex_state;

#define P PARAM_FLAG_PERSISTENT

static const param_def_t head_reflex_params[] = {
    PARAM_BOOL("reflex.enable", head_reflex_state.enabled, 1, P, "Head reflex on"),
    PARAM_F32("reflex.on_deg", head_reflex_state.on_deg, 5.0f, 90.0f, 40.0f, P, "deg",
              "Fire when the tilt exceeds this"),
    PARAM_F32("reflex.off_deg", head_reflex_state.off_deg, 0.0f, 90.0f, 20.0f, P, "deg",
              "Release when the tilt has stayed below this for release_ms"),
    PARAM_F32("reflex.freefall_g", head_reflex_state.freefall_g, 0.0f, 1.0f, 0.35f, P, "g",
              "Fire when the acceleration magnitude drops below this"),
    PARAM_U16("reflex.release_ms", head_reflex_state.release_ms, 0, 10000, 500, P, "ms",
              "Calm time before the reflex releases"),
    PARAM_F32("reflex.filter", head_reflex_state.filter, 0.0f, 0.95f, 0.6f, P, "",
              "Low-pass factor p of the accelerations (out = in (1 - p) + out p)"),
    PARAM_BOOL("reflex.use_attitude", head_reflex_state.use_attitude, 1, P,
               "Judge the tilt of the attitude filter (gyros and accelerometers), not of the "
               "accelerometers alone"),
    PARAM_F32("reflex.lead_ms", head_reflex_state.lead_ms, 0.0f, 1000.0f, 150.0f, P, "ms",
              "Look-ahead: fire when tilt + tilt rate x lead exceeds on_deg"),
    PARAM_F32("reflex.freefall_ms", head_reflex_state.freefall_ms, 0.0f, 1000.0f, 60.0f, P, "ms",
              "How long the acceleration must stay below freefall_g"),
    PARAM_F32("reflex.safe_tilt_deg", head_reflex_state.safe_tilt_deg, -40.0f, 60.0f, 50.0f, P,
              "deg", "Head tilt of the safe pose (chin to the chest)"),
};
#undef P

unsigned head_reflex_register_params(void)
{
    return PARAM_REGISTER_TABLE(head_reflex_params);
}

void head_reflex_reset(void)
{
    head_reflex_state_t *r = &head_reflex_state;
    r->acc[0] = r->acc[1] = 0.0f;
    r->acc[2] = 1.0f;
    r->tilt_deg = 0.0f;
    r->magnitude_g = 1.0f;
    r->active = 0;
    r->calm_ms = 0;
}

void head_reflex_set_attitude(float roll, float pitch, float roll_rate, float pitch_rate)
{
    head_reflex_state_t *r = &head_reflex_state;
    r->roll = roll;
    r->pitch = pitch;
    r->roll_rate = roll_rate;
    r->pitch_rate = pitch_rate;
}

void head_reflex_process(const float accel_g[3], uint32_t cycle, float *targets)
{
    head_reflex_state_t *r = &head_reflex_state;
    unsigned i;
    float horiz;
    for (i = 0; i < 3u; i++) {
        float v = accel_g[i];
        if ((v - v) == 0.0f) {
            r->acc[i] = v * (1.0f - r->filter) + r->acc[i] * r->filter;
        }
    }
    horiz = sqrtf(r->acc[0] * r->acc[0] + r->acc[1] * r->acc[1]);
    r->magnitude_g = sqrtf(horiz * horiz + r->acc[2] * r->acc[2]);
    r->tilt_deg = atan2f(horiz, r->acc[2]) * DEG_PER_RAD;
    if (r->use_attitude) {
        /* The fused tilt instead: walking's jolts swing the accelerometers' direction by 20
         * degrees and more, the fused estimate by a few. The lead term looks ahead along the
         * rate at which the tilt grows, so the reflex fires while a fall has time left. */
        float tilt = sqrtf(r->roll * r->roll + r->pitch * r->pitch);
        float grow = tilt > 1e-3f ? (r->roll * r->roll_rate + r->pitch * r->pitch_rate) / tilt
                                  : 0.0f;
        r->tilt_deg = tilt * DEG_PER_RAD;
        r->tilt_rate_deg_s = grow * DEG_PER_RAD;
    } else {
        r->tilt_rate_deg_s = 0.0f;
    }
    r->predicted_deg = r->tilt_deg + (r->tilt_rate_deg_s > 0.0f ? r->tilt_rate_deg_s : 0.0f) *
                                         r->lead_ms * 0.001f;
    /* Free fall must last freefall_ms: a foot landing or the hips dropping at a step make the
     * measured acceleration dip below half a g for a cycle or two. */
    if (r->magnitude_g < r->freefall_g) {
        r->freefall_cycles = r->freefall_cycles < 0xFFFFu ? (uint16_t)(r->freefall_cycles + 1u)
                                                          : r->freefall_cycles;
    } else {
        r->freefall_cycles = 0;
    }
    if (!r->enabled) {
        r->active = 0;
        return;
    }
    if (!r->active) {
        if (r->predicted_deg > r->on_deg ||
            (r->magnitude_g < r->freefall_g && 10.0f * (float)r->freefall_cycles >= r->freefall_ms)) {
            r->active = 1;
            r->calm_ms = 0;
            r->triggers++;
            r->fired_cycle = cycle;
        }
    } else if (r->tilt_deg < r->off_deg && r->magnitude_g >= r->freefall_g) {
        r->calm_ms = (uint16_t)(r->calm_ms + 10u);
        if (r->calm_ms >= r->release_ms) {
            r->active = 0;
        }
    } else {
        r->calm_ms = 0;
    }
    if (r->active) {
        targets[JOINT_HEAD_PAN] = 0.0f;
        targets[JOINT_HEAD_TILT] = r->safe_tilt_deg * RAD_PER_DEG;
    }
}
