/*
 * head_path.h - HeadPath: keyframe paths for head pan and tilt, abortable at any time.
 *
 * Runs before the active motion module every cycle and sets the head joints (the module may
 * override them). Paths: none (the head keeps its angles), look-at (move to a commanded pan
 * and tilt within a given time and hold), scan (sweep left-up, right-up, right-down,
 * left-down, for ever). A new command replaces the running path at once, starting from the
 * head's current angles, so nothing jumps.
 */
#ifndef HEAD_PATH_H
#define HEAD_PATH_H

#include <stdint.h>

#include "keyframe.h"

typedef enum {
    HEAD_PATH_NONE = 0,
    HEAD_PATH_LOOK_AT = 1,
    HEAD_PATH_SCAN = 2,
    HEAD_PATH_COUNT = 3
} head_path_id_t;

typedef struct {
    uint8_t path;             /* head_path_id_t */
    int16_t look_ddeg[2];     /* look-at target: pan, tilt (0.1 degree) */
    uint16_t look_ms;
    float pan;                /* rad, last output */
    float tilt;
    kf_state_t look_state;    /* the look-at path's single state (in RAM: its angles vary) */
    kf_action_t look_action;
    kf_player_t player;
} head_path_state_t;

extern head_path_state_t head_path_state;

void head_path_reset(void);
/* Start a path; pan/tilt (0.1 degree) and time only for look-at. 0, or -1 for bad values. */
int head_path_start(uint8_t path, int16_t pan_ddeg, int16_t tilt_ddeg, uint16_t time_ms,
                    const float *current);
/* One cycle: write the head joints into targets. */
void head_path_process(float *targets);

#define HEAD_PAN_LIMIT_DDEG 1200
#define HEAD_TILT_MIN_DDEG (-400)
#define HEAD_TILT_MAX_DDEG 600

#endif /* HEAD_PATH_H */
