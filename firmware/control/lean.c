/*
 * lean.c - the load-driven lean against a lasting side push (see lean.h).
 *
 * Defaults tuned on the simulated robot (bench/lean_threshold.py, scenario push-side-standing):
 * at gain 2 and a 300 ms filter the standing robot stands through a side push building up
 * over 2 s and held to 4 s of 8.0-9.7 N instead of 5.7 N without balance or with the PIDs
 * alone (seeds 0-1, both sides); gain 4 rocked it over, an unfiltered load made it fall with
 * no push at all. The rate gate keeps a short shove's rocking from being integrated: without
 * it a 0.1 s push it took at 1.47 N s felled it from 1.38 N s.
 */
#include "lean.h"

#include "param.h"

#define LEAN_DT_MS 10.0f
/* Off its feet (walking, kicking) the sway returns ten times faster than while standing. */
#define LEAN_AWAY_LEAK_FACTOR 10.0f

lean_state_t lean_state;

#define P PARAM_FLAG_PERSISTENT
static const param_def_t lean_params[] = {
    PARAM_F32("balance.lean.gain", lean_state.gain, -20.0f, 20.0f, 2.0f, P, "rad/s",
              "Lean rate per unit of summed ankle-roll load (0: no lean)"),
    PARAM_F32("balance.lean.filter_ms", lean_state.filter_ms, 10.0f, 5000.0f, 300.0f, P, "ms",
              "Time constant of the ankle-roll load's low-pass"),
    PARAM_F32("balance.lean.limit", lean_state.limit, 0.0f, 0.5f, 0.3f, P, "rad",
              "Largest lean (hip and ankle roll of the parallelogram sway)"),
    PARAM_F32("balance.lean.leak_ms", lean_state.leak_ms, 100.0f, 60000.0f, 5000.0f, P, "ms",
              "Time constant of the lean's return to upright while standing"),
    PARAM_F32("balance.lean.rate_gate", lean_state.rate_gate, 0.0f, 10.0f, 0.2f, P, "rad/s",
              "Roll rate above which the lean integrates nothing"),
};
#undef P

unsigned lean_register_params(void)
{
    return PARAM_REGISTER_TABLE(lean_params);
}

void lean_reset(void)
{
    lean_state.load = 0.0f;
    lean_state.sway = 0.0f;
    lean_state.active = 0;
}

static float fraction_of_cycle(float time_constant_ms)
{
    float a = time_constant_ms > 0.0f ? LEAN_DT_MS / time_constant_ms : 1.0f;
    return a > 1.0f ? 1.0f : a;
}

float lean_step(float ankle_roll_load, float roll_rate, int standing)
{
    lean_state_t *s = &lean_state;
    float leak = fraction_of_cycle(s->leak_ms);
    if (ankle_roll_load != ankle_roll_load) {
        ankle_roll_load = 0.0f;
    }
    s->load += (ankle_roll_load - s->load) * fraction_of_cycle(s->filter_ms);
    /* (a NaN rate fails the comparison: no integration) */
    s->active = (uint8_t)(standing && (roll_rate < 0.0f ? -roll_rate : roll_rate) < s->rate_gate);
    if (s->active) {
        s->sway += s->gain * s->load * (LEAN_DT_MS / 1000.0f) - s->sway * leak;
    } else {
        leak *= LEAN_AWAY_LEAK_FACTOR;
        s->sway -= s->sway * (leak > 1.0f ? 1.0f : leak);
    }
    if (s->sway > s->limit) {
        s->sway = s->limit;
    } else if (s->sway < -s->limit) {
        s->sway = -s->limit;
    }
    return s->sway;
}
