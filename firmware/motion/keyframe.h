/*
 * keyframe.h - the keyframe state machine shared by SpecialAction and HeadPath.
 *
 * An action is a list of states over a fixed set of joints. Each state holds the joints'
 * angles, a dwell time over which the player interpolates linearly from where the joints were
 * when the state was entered, and two successors: `next`, and `next_abort`, taken instead
 * when the abort signal is set (so an aborted kick still ends on both feet). KF_END ends it.
 */
#ifndef KEYFRAME_H
#define KEYFRAME_H

#include <stdint.h>

#include "joints.h"

#define KF_END 0xFFu

typedef struct {
    const int16_t *angle_ddeg; /* one per joint of the action, 0.1 degree */
    uint16_t dwell_ms;         /* time to move there from the previous state */
    uint8_t next;              /* successor index, or KF_END */
    uint8_t next_abort;        /* successor when aborted, or KF_END */
    uint8_t support;           /* support_foot_t while in this state */
} kf_state_t;

typedef struct {
    const char *name;
    uint8_t joint_count;
    const uint8_t *joints;     /* joint_id_t of each angle column */
    uint8_t state_count;
    const kf_state_t *states;
} kf_action_t;

typedef struct {
    const kf_action_t *action; /* 0 when idle */
    uint8_t state;             /* index of the state being approached */
    uint8_t running;
    uint8_t abort;
    uint8_t support;
    uint16_t elapsed_ms;       /* time spent in the current state */
    uint32_t states_entered;
    float from[JOINT_COUNT];   /* angles when the state was entered, by joint column */
    float out[JOINT_COUNT];    /* current interpolated angles, by joint column */
} kf_player_t;

/* Start an action at state 0 from the given current targets (JOINT_COUNT, by joint ID). */
void kf_start(kf_player_t *p, const kf_action_t *action, const float *current);
void kf_abort(kf_player_t *p);
/* Advance dt_ms and write the action's joints into targets; returns running (0 when done). */
int kf_step(kf_player_t *p, uint16_t dt_ms, float *targets);

/* Structural check of an action: successors in range, dwell > 0; 0 if consistent. */
int kf_check(const kf_action_t *action);

#define KF_DDEG_TO_RAD 0.00174532925f

#endif /* KEYFRAME_H */
