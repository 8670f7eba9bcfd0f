/*
 * keyframe.c - the keyframe player (see keyframe.h).
 *
 * Dwell times are counted in whole milliseconds so a player's progress is exact and the
 * workbench sees an integer; the interpolation itself is one multiply-add per joint.
 */
#include "keyframe.h"

#include <string.h>

static void enter(kf_player_t *p, uint8_t state)
{
    uint8_t i;
    p->state = state;
    p->elapsed_ms = 0;
    p->states_entered++;
    for (i = 0; i < p->action->joint_count; i++) {
        p->from[i] = p->out[i];
    }
    p->support = p->action->states[state].support;
}

void kf_start(kf_player_t *p, const kf_action_t *action, const float *current)
{
    uint8_t i;
    memset(p, 0, sizeof *p);
    if (action == 0 || action->state_count == 0 || kf_check(action) != 0) {
        return;
    }
    p->action = action;
    for (i = 0; i < action->joint_count; i++) {
        p->out[i] = current[action->joints[i]];
    }
    p->running = 1;
    enter(p, 0);
}

void kf_abort(kf_player_t *p)
{
    p->abort = 1;
}

int kf_step(kf_player_t *p, uint16_t dt_ms, float *targets)
{
    const kf_state_t *st;
    uint8_t i;
    float u;
    if (!p->running) {
        return 0;
    }
    st = &p->action->states[p->state];
    p->elapsed_ms = (uint16_t)(p->elapsed_ms + dt_ms);
    if (p->elapsed_ms >= st->dwell_ms) {
        uint8_t next = p->abort ? st->next_abort : st->next;
        for (i = 0; i < p->action->joint_count; i++) {
            p->out[i] = (float)st->angle_ddeg[i] * KF_DDEG_TO_RAD;
        }
        if (next == KF_END) {
            p->running = 0;
        } else {
            enter(p, next);
        }
    } else {
        u = (float)p->elapsed_ms / (float)st->dwell_ms;
        for (i = 0; i < p->action->joint_count; i++) {
            float to = (float)st->angle_ddeg[i] * KF_DDEG_TO_RAD;
            p->out[i] = p->from[i] + (to - p->from[i]) * u;
        }
    }
    for (i = 0; i < p->action->joint_count; i++) {
        targets[p->action->joints[i]] = p->out[i];
    }
    return p->running;
}

int kf_check(const kf_action_t *a)
{
    uint8_t i;
    if (a->joint_count > JOINT_COUNT || a->joints == 0 || a->states == 0) {
        return -1;
    }
    for (i = 0; i < a->joint_count; i++) {
        if (a->joints[i] >= JOINT_COUNT) {
            return -1;
        }
    }
    for (i = 0; i < a->state_count; i++) {
        const kf_state_t *s = &a->states[i];
        if (s->dwell_ms == 0 || s->angle_ddeg == 0 ||
            (s->next != KF_END && s->next >= a->state_count) ||
            (s->next_abort != KF_END && s->next_abort >= a->state_count)) {
            return -1;
        }
    }
    return 0;
}
