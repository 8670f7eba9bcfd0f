/*
 * head_path.c - the HeadPath paths and their player (see head_path.h).
 */
#include "head_path.h"

#include <string.h>

head_path_state_t head_path_state;

static const uint8_t head_joints[] = {JOINT_HEAD_PAN, JOINT_HEAD_TILT};

static const int16_t scan_lu[] = {700, 100};
static const int16_t scan_ru[] = {-700, 100};
static const int16_t scan_rd[] = {-700, 350};
static const int16_t scan_ld[] = {700, 350};
/* A closed loop: the abort successors end the path at its current state. */
static const kf_state_t scan_states[] = {
    {scan_lu, 900, 1, KF_END, SUPPORT_BOTH},
    {scan_ru, 1400, 2, KF_END, SUPPORT_BOTH},
    {scan_rd, 500, 3, KF_END, SUPPORT_BOTH},
    {scan_ld, 1400, 0, KF_END, SUPPORT_BOTH},
};
static const kf_action_t scan_action = {"scan", 2, head_joints, 4, scan_states};

void head_path_reset(void)
{
    memset(&head_path_state, 0, sizeof head_path_state);
}

int head_path_start(uint8_t path, int16_t pan_ddeg, int16_t tilt_ddeg, uint16_t time_ms,
                    const float *current)
{
    head_path_state_t *h = &head_path_state;
    if (path >= HEAD_PATH_COUNT) {
        return -1;
    }
    if (path == HEAD_PATH_LOOK_AT &&
        (pan_ddeg > HEAD_PAN_LIMIT_DDEG || pan_ddeg < -HEAD_PAN_LIMIT_DDEG ||
         tilt_ddeg > HEAD_TILT_MAX_DDEG || tilt_ddeg < HEAD_TILT_MIN_DDEG || time_ms > 10000u)) {
        return -1;
    }
    h->path = path;
    if (path == HEAD_PATH_NONE) {
        h->player.running = 0;
        return 0;
    }
    if (path == HEAD_PATH_LOOK_AT) {
        h->look_ddeg[0] = pan_ddeg;
        h->look_ddeg[1] = tilt_ddeg;
        h->look_ms = time_ms < 10u ? 10u : time_ms;
        h->look_state.angle_ddeg = h->look_ddeg;
        h->look_state.dwell_ms = h->look_ms;
        h->look_state.next = KF_END;
        h->look_state.next_abort = KF_END;
        h->look_state.support = SUPPORT_BOTH;
        h->look_action.name = "look_at";
        h->look_action.joint_count = 2;
        h->look_action.joints = head_joints;
        h->look_action.state_count = 1;
        h->look_action.states = &h->look_state;
        kf_start(&h->player, &h->look_action, current);
    } else {
        kf_start(&h->player, &scan_action, current);
    }
    return 0;
}

void head_path_process(float *targets)
{
    head_path_state_t *h = &head_path_state;
    if (h->player.running) {
        (void)kf_step(&h->player, 10u, targets);
    } else if (h->path == HEAD_PATH_LOOK_AT && h->player.action != 0) {
        /* Hold the target once reached. */
        targets[JOINT_HEAD_PAN] = (float)h->look_ddeg[0] * KF_DDEG_TO_RAD;
        targets[JOINT_HEAD_TILT] = (float)h->look_ddeg[1] * KF_DDEG_TO_RAD;
    }
    h->pan = targets[JOINT_HEAD_PAN];
    h->tilt = targets[JOINT_HEAD_TILT];
}
