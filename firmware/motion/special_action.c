/*
 * special_action.c - the SpecialAction module and its built-in actions (see special_action.h).
 *
 * Poses are in 0.1 degree over the 19 body joints (the head belongs to HeadPath) in joint
 * order: left leg (hip yaw, roll, pitch, knee, ankle pitch, roll), left arm (shoulder pitch,
 * roll, elbow), right leg, right arm, waist yaw. The kicks and the crouch are tuned on the
 * simulated robot (the kicks shift the hips 13 degrees over the support foot: at 9 the robot
 * fell toward the lifted foot), and so are the stand-ups (scenarios standup-front and
 * standup-back, tests/sim/test_standup.py). Both need the hip to flex to 130, the knee to
 * -150 and the ankle to 80 degrees (robot_config.c): only that deep a squat puts the feet
 * under the centre of mass while the hands still touch the floor; within the earlier 100,
 * -140 and 60 degrees every flat-footed pose with the centre of mass over the feet kept the
 * hands 6 cm or more above the floor. The face-down stand-up works on every seed tried and
 * with all its dwell times scaled by 0.8 to 1.25. The face-up one rolls backward over the
 * shoulders onto the front first. The roll only gets over if it starts from rest and is
 * thrown fast: the tuck rocks the robot 55 degrees back and must be held until that has died
 * out (held 200 ms the throw started while still rocking and got over on 3 of 5 seeds, the
 * straight arms propping the robot at 140 degrees of tilt on the others), and the arms and
 * hips must swing in at once (a 350 ms ramp got over on none). Held 250 to 500 ms and ramped
 * in 10 to 100 ms it got over on all of seeds 0-4 (40 of 40 runs through the firmware).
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

/* Both legs alike, no hip roll, the arms' shoulder roll given (left; the right mirrored). */
#define ARMS(hp, kn, ap, sp, sr, el) \
    {0, 0, hp, kn, ap, 0, sp, sr, el, 0, 0, hp, kn, ap, 0, sp, -(sr), el, 0}

/* Face down: the arms go out sideways along the floor, turn and swing down under the
 * shoulders (a push-up that does not drag the hands through the floor), the knees come under
 * the chest; then on hands and flat feet (hip 130, knee -150, ankle 80: torso 55 degrees
 * forward, the centre of mass between hands and toes), the ankles and arms take the torso
 * back until the centre of mass is over the feet, the hands lift and the legs unfold. */
static const int16_t pf_spread[] = ARMS(150, -300, 150, 0, 900, 0);
static const int16_t pf_turn[] = ARMS(150, -300, 150, 900, 900, 0);
static const int16_t pf_press[] = ARMS(150, -300, 150, 900, 50, 0);
static const int16_t pf_kneel[] = ARMS(1300, -1500, 300, 900, 50, 0);
static const int16_t p_crawl[] = ARMS(1300, -1500, 800, 600, 50, 0);
static const int16_t p_shift[] = ARMS(1300, -1500, 700, 500, 50, 0);
static const int16_t p_over_feet[] = ARMS(1300, -1500, 600, 400, 50, 0);
static const int16_t p_rise[] = SYM(1100, -1450, 600, 0, 0, 200);

/* Face up: sit up, tuck the legs, and roll backward over the shoulders with the arms pushing
 * the floor behind the head; when the roll gets over it lands kneeling face down, the legs
 * still tucked. The arms swing out sideways and round to under the shoulders and push up onto
 * hands and feet, and the rest is the face-down stand-up from p_crawl on. */
static const int16_t pb_flat[] = SYM(0, 0, 0, 0, 0, 0);
static const int16_t pb_sit[] = SYM(1000, 0, 0, 0, 0, 0);
static const int16_t pb_tuck[] = SYM(1000, -1500, 800, 0, -300, 0);
static const int16_t pb_roll[] = SYM(1300, -1500, 700, 0, -1200, 0);
static const int16_t pb_wide[] = ARMS(1300, -1500, 700, -1200, 900, 0);
static const int16_t pb_reach[] = ARMS(1300, -1500, 700, 1100, 900, 0);
static const int16_t pb_press[] = ARMS(1300, -1500, 800, 1100, 50, 0);

/* Kick with the left foot: weight onto the right foot, lift, swing back, kick, put down. */
static const int16_t kl_shift[] = LEGS(150, -300, 150, 150, -300, 150, 130);
static const int16_t kl_lift[] = LEGS(450, -800, 350, 150, -300, 150, 130);
static const int16_t kl_back[] = LEGS(150, -900, 300, 150, -300, 150, 130);
static const int16_t kl_kick[] = LEGS(600, -250, 50, 150, -300, 150, 130);
static const int16_t kr_shift[] = LEGS_MIRROR(150, -300, 150, 150, -300, 150, 130);
static const int16_t kr_lift[] = LEGS_MIRROR(450, -800, 350, 150, -300, 150, 130);
static const int16_t kr_back[] = LEGS_MIRROR(150, -900, 300, 150, -300, 150, 130);
static const int16_t kr_kick[] = LEGS_MIRROR(600, -250, 50, 150, -300, 150, 130);

/* A stand-up cannot stop half-way (it would leave the robot kneeling or on its head), so an
 * abort plays on to the end; balance (SUPPORT_BOTH) only acts once the robot is on its feet. */
static const kf_state_t s_standup_front[] = {
    {pf_spread, 300, 1, 1, SUPPORT_NONE},
    {pf_turn, 300, 2, 2, SUPPORT_NONE},
    {pf_press, 400, 3, 3, SUPPORT_NONE},
    {pf_kneel, 700, 4, 4, SUPPORT_NONE},
    {p_crawl, 500, 5, 5, SUPPORT_NONE},
    {p_crawl, 200, 6, 6, SUPPORT_NONE},
    {p_shift, 400, 7, 7, SUPPORT_NONE},
    {p_over_feet, 400, 8, 8, SUPPORT_NONE},
    {p_over_feet, 200, 9, 9, SUPPORT_NONE},
    {p_rise, 700, 10, 10, SUPPORT_BOTH},
    {p_stand, 800, KF_END, KF_END, SUPPORT_BOTH},
};
static const kf_state_t s_standup_back[] = {
    {pb_flat, 300, 1, 1, SUPPORT_NONE},
    {pb_sit, 800, 2, 2, SUPPORT_NONE},
    {pb_sit, 200, 3, 3, SUPPORT_NONE},
    {pb_tuck, 600, 4, 4, SUPPORT_NONE},
    {pb_tuck, 400, 5, 5, SUPPORT_NONE},
    {pb_roll, 50, 6, 6, SUPPORT_NONE},
    {pb_roll, 550, 7, 7, SUPPORT_NONE},
    {pb_wide, 300, 8, 8, SUPPORT_NONE},
    {pb_reach, 400, 9, 9, SUPPORT_NONE},
    {pb_press, 400, 10, 10, SUPPORT_NONE},
    {pb_press, 200, 11, 11, SUPPORT_NONE},
    {p_crawl, 500, 12, 12, SUPPORT_NONE},
    {p_crawl, 200, 13, 13, SUPPORT_NONE},
    {p_shift, 400, 14, 14, SUPPORT_NONE},
    {p_over_feet, 400, 15, 15, SUPPORT_NONE},
    {p_over_feet, 200, 16, 16, SUPPORT_NONE},
    {p_rise, 700, 17, 17, SUPPORT_BOTH},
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
    if (sa_state.selected >= SA_COUNT) {
        /* sa_state is writable from the PC: a number that names no action plays nothing. */
        sa_state.playing = SA_NONE;
        return;
    }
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
