/*
 * stand.c - the Stand module (see stand.h): linear interpolation into the standing pose.
 */
#include "stand.h"

#include <string.h>

#include "param.h"

stand_state_t stand_state;
static uint16_t stand_time_ms = 1000u;

static const param_def_t stand_time_param =
    PARAM_U16("motion.stand_time_ms", stand_time_ms, 100, 5000, 1000, PARAM_FLAG_PERSISTENT, "ms",
              "Time the Stand module takes to reach the standing pose");

unsigned stand_register_params(void)
{
    return param_register(&stand_time_param) == PARAM_NO_ID;
}

static void stand_init(const float *current)
{
    memcpy(stand_state.from, current, sizeof stand_state.from);
    stand_state.progress = 0.0f;
}

static void stand_process(motion_frame_t *f)
{
    float pose[JOINT_COUNT];
    unsigned i;
    motion_standing_pose(pose);
    stand_state.progress += (float)MOTION_DT_MS / (float)(stand_time_ms ? stand_time_ms : 1u);
    if (stand_state.progress > 1.0f) {
        stand_state.progress = 1.0f;
    }
    for (i = 0; i < JOINT_COUNT; i++) {
        if (i != JOINT_HEAD_PAN && i != JOINT_HEAD_TILT) {
            f->targets[i] = stand_state.from[i] + (pose[i] - stand_state.from[i]) *
                                                      stand_state.progress;
        }
    }
    f->support = SUPPORT_BOTH;
}

static void stand_request_stop(void)
{
}

static int stand_stable(void)
{
    return stand_state.progress >= 1.0f;
}

const motion_module_t stand_module = {"stand", stand_init, stand_process, stand_request_stop,
                                      stand_stable};
