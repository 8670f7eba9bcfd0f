/*
 * special_action.c - the SpecialAction module and its built-in actions (see special_action.h).
 *
 * Poses are in 0.1 degree over the 19 body joints (the head belongs to HeadPath) in joint
 * order: left leg (hip yaw, roll, pitch, knee, ankle pitch, roll), left arm (shoulder pitch,
 * roll, elbow), right leg, right arm, waist yaw. The kicks and the crouch are tuned on the
 * simulated robot (the kicks shift the hips 13 degrees over the support foot: at 9 the robot
 * fell toward the lifted foot); the two stand-up actions are still a first guess from the
 * geometry and do not get the simulated robot up (see tests/sim/test_motion_scenarios.py).
 */
#include "special_action.h"

#include <string.h>

sa_state_t sa_state;

static const uint8_t sa_body_joints[] = {
    JOINT_LEFT_HIP_YAW, JOINT_LEFT_HIP_ROLL, JOINT_LEFT_HIP_PITCH, JOINT_LEFT_KNEE_PITCH,
    JOINT_LEFT_ANKLE_PITCH, JOINT_LEFT_ANKLE_ROLL, JOINT_LEFT_SHOULDER_PITCH,
    JOINT_LEFT_SHOULDER_ROLL, JOINT_LEFT_ELBOW_PITCH, JOINT_RIGHT_HIP_YAW, JOINT_RIGHT_HIP_ROLL,
    JOINT_RIGHT_HIP_PITCH, JOINT_RIGHT_KNEE_PITCH, JOINT_RIGHT_ANKLE_PITCH,
    JOINT_RIGHT_ANKLE_ROLL, JOINT_RIGHT_SHOULDER_PITCH, JOINT_RIGHT_SHOULDER_ROLL,
    JOINT_RIGHT_ELBOW_PITCH, JOINT_WAIST_YAW,
};
#define SA_JOINTS ((uint8_t)(sizeof sa_body_joints))

/* Both legs alike (hip pitch, knee, ankle pitch, roll), arms alike (shoulder pitch, elbow). */
#define SYM(hp, kn, ap, roll, sp, el) \
    {0, roll, hp, kn, ap, -(roll), sp, 80, el, 0, roll, hp, kn, ap, -(roll), sp, -80, el, 0}
/* Left leg (kick side) and right leg given separately, the hips rolled by roll. */
#define LEGS(lhp, lkn, lap, rhp, rkn, rap, roll) \
    {0, roll, lhp, lkn, lap, -(roll), 0, 80, 200, 0, roll, rhp, rkn, rap, -(roll), 0, -80, 200, 0}
/* The same with left and right swapped and the roll mirrored. */
#define LEGS_MIRROR(lhp, lkn, lap, rhp, rkn, rap, roll) \
    {0, -(roll), rhp, rkn, rap, roll, 0, 80, 200, 0, -(roll), lhp, lkn, lap, roll, 0, -80, 200, 0}

static const int16_t p_stand[] = SYM(150, -300, 150, 0, 0, 200);
static const int16_t p_crouch[] = SYM(500, -1000, 500, 0, 150, 300);

/* Face down: arms reach forward over the head, legs tuck, arms push the torso up. */
static const int16_t pf_reach[] = SYM(100, -100, 0, 0, 1500, 0);
static const int16_t pf_tuck[] = SYM(900, -1300, 500, 0, 900, 0);
static const int16_t pf_push[] = SYM(1100, -1350, 500, 0, -300, 0);
static const int16_t p_squat[] = SYM(700, -1300, 600, 0, 0, 200);

/* Face up: arms back to prop, sit up, fold forward over the feet. */
static const int16_t pb_prop[] = SYM(600, -200, 0, 0, -900, 0);
static const int16_t pb_sit[] = SYM(1100, -1300, 500, 0, -1200, 0);
static const int16_t pb_fold[] = SYM(1200, -1350, 700, 0, 700, 0);

/* Kick with the left foot: weight onto the right foot, lift, swing back, kick, put down. */
static const int16_t kl_shift[] = LEGS(150, -300, 150, 150, -300, 150, 130);
static const int16_t kl_lift[] = LEGS(450, -800, 350, 150, -300, 150, 130);
static const int16_t kl_back[] = LEGS(150, -900, 300, 150, -300, 150, 130);
static const int16_t kl_kick[] = LEGS(600, -250, 50, 150, -300, 150, 130);
static const int16_t kr_shift[] = LEGS_MIRROR(150, -300, 150, 150, -300, 150, 130);
static const int16_t kr_lift[] = LEGS_MIRROR(450, -800, 350, 150, -300, 150, 130);
static const int16_t kr_back[] = LEGS_MIRROR(150, -900, 300, 150, -300, 150, 130);
static const int16_t kr_kick[] = LEGS_MIRROR(600, -250, 50, 150, -300, 150, 130);

static const kf_state_t s_standup_front[] = {
    {pf_reach, 600, 1, 3, SUPPORT_NONE},
    {pf_tuck, 700, 2, 3, SUPPORT_NONE},
    {pf_push, 800, 3, 3, SUPPORT_BOTH},
    {p_squat, 800, 4, 4, SUPPORT_BOTH},
    {p_stand, 800, KF_END, KF_END, SUPPORT_BOTH},
};
static const kf_state_t s_standup_back[] = {
    {pb_prop, 600, 1, 3, SUPPORT_NONE},
    {pb_sit, 800, 2, 3, SUPPORT_NONE},
    {pb_fold, 800, 3, 3, SUPPORT_BOTH},
    {p_squat, 800, 4, 4, SUPPORT_BOTH},
    {p_stand, 800, KF_END, KF_END, SUPPORT_BOTH},
};
/* An abort before the kick puts the lifted foot straight down again (state 4). */
static const kf_state_t s_kick_left[] = {
    {kl_shift, 500, 1, 5, SUPPORT_BOTH},
    {kl_lift, 350, 2, 4, SUPPORT_RIGHT},
    {kl_back, 250, 3, 4, SUPPORT_RIGHT},
    {kl_kick, 120, 4, 4, SUPPORT_RIGHT},
    {kl_shift, 400, 5, 5, SUPPORT_BOTH},
    {p_stand, 500, KF_END, KF_END, SUPPORT_BOTH},
};
static const kf_state_t s_kick_right[] = {
    {kr_shift, 500, 1, 5, SUPPORT_BOTH},
    {kr_lift, 350, 2, 4, SUPPORT_LEFT},
    {kr_back, 250, 3, 4, SUPPORT_LEFT},
    {kr_kick, 120, 4, 4, SUPPORT_LEFT},
    {kr_shift, 400, 5, 5, SUPPORT_BOTH},
    {p_stand, 500, KF_END, KF_END, SUPPORT_BOTH},
};
/* Crouch and stay there; an abort (another module requested) stands up again. */
static const kf_state_t s_crouch[] = {
    {p_crouch, 600, KF_END, 1, SUPPORT_BOTH},
    {p_stand, 600, KF_END, KF_END, SUPPORT_BOTH},
};

#define ACTION(name, states) {name, SA_JOINTS, sa_body_joints, \
    (uint8_t)(sizeof states / sizeof states[0]), states}
static const kf_action_t sa_actions[SA_COUNT] = {
    ACTION("standup_front", s_standup_front),
    ACTION("standup_back", s_standup_back),
    ACTION("kick_left", s_kick_left),
    ACTION("kick_right", s_kick_right),
    ACTION("crouch", s_crouch),
};

const kf_action_t *sa_action(uint8_t id)
{
    return id < SA_COUNT ? &sa_actions[id] : 0;
}

uint8_t sa_find(const char *name, uint8_t len)
{
    uint8_t i;
    for (i = 0; i < SA_COUNT; i++) {
        if (strlen(sa_actions[i].name) == len && memcmp(sa_actions[i].name, name, len) == 0) {
            return i;
        }
    }
    return SA_NONE;
}

int sa_select(uint8_t id)
{
    if (id >= SA_COUNT) {
        return -1;
    }
    sa_state.selected = id;
    return 0;
}

static void sa_init(const float *current)
{
    sa_state.playing = sa_state.selected;
    kf_start(&sa_state.player, &sa_actions[sa_state.selected], current);
}

static void sa_process(motion_frame_t *f)
{
    if (sa_state.playing != SA_NONE) {
        if (!kf_step(&sa_state.player, MOTION_DT_MS, f->targets)) {
            sa_state.playing = SA_NONE;
            sa_state.played++;
        }
    }
    f->support = (support_foot_t)sa_state.player.support;
}

static void sa_request_stop(void)
{
    kf_abort(&sa_state.player);
}

static int sa_stable(void)
{
    return sa_state.playing == SA_NONE;
}

const motion_module_t sa_module = {"special_action", sa_init, sa_process, sa_request_stop,
                                   sa_stable};
