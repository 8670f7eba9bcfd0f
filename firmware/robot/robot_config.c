/*
 * robot_config.c - the joint model: wiring and limits of the 21 joints as parameters, the
 * standing pose, and the conversion between joint angles and servo units.
 *
 * The defaults are the wiring of the simulated robot (firmware_bridge/simbody/joints.py): bus
 * 0 carries IDs 1-10 (left leg, left arm, head pan), bus 1 IDs 11-21; the right leg's yaw and
 * roll servos, the right ankle roll and right shoulder roll are mounted mirrored. On a real
 * robot the offsets are calibrated per servo and saved with the other persistent parameters.
 */
#include "robot_config.h"

#include "param.h"
#include "robot.h"

#define RAD_PER_DEG 0.017453292519943295f
/* One RX-28/RX-64 position unit: 300 degrees over 1024 steps. */
#define RAD_PER_UNIT (300.0f * RAD_PER_DEG / 1024.0f)
#define UNITS_CENTRE 512
#define UNITS_MAX 1023

robot_joint_config_t robot_joints[JOINT_COUNT];
float robot_hold_pose[JOINT_COUNT];

#define P_FLAGS PARAM_FLAG_PERSISTENT
/* The six parameters of one joint: its index, name, servo ID, bus, mirrored mounting and limits
 * in degrees. */
#define JOINT_PARAMS(IDX, NAME, SID, SBUS, REV, LO, HI)                                        \
    PARAM_U8("joint." NAME ".id", robot_joints[IDX].servo_id, 0, 253, SID, P_FLAGS, "",         \
             "Dynamixel ID of the joint's servo"),                                              \
    PARAM_U8("joint." NAME ".bus", robot_joints[IDX].bus, 0, ROBOT_BUS_COUNT - 1u, SBUS,        \
             P_FLAGS, "", "Servo bus the joint's servo is on"),                                 \
    PARAM_BOOL("joint." NAME ".reversed", robot_joints[IDX].reversed, REV, P_FLAGS,             \
               "Servo mounted mirrored: its units fall as the angle grows"),                    \
    PARAM_I16("joint." NAME ".offset", robot_joints[IDX].offset_units, -512, 511, 0, P_FLAGS,   \
              "units", "Servo position of the joint's zero minus 512 (assembly offset)"),       \
    PARAM_F32("joint." NAME ".min_deg", robot_joints[IDX].min_deg, -150.0f, 150.0f, LO,         \
              P_FLAGS, "deg", "Lowest angle a target may command"),                             \
    PARAM_F32("joint." NAME ".max_deg", robot_joints[IDX].max_deg, -150.0f, 150.0f, HI,         \
              P_FLAGS, "deg", "Highest angle a target may command")

static const param_def_t joint_params[] = {
    JOINT_PARAMS(JOINT_LEFT_HIP_YAW, "left_hip_yaw", 1, 0, 0, -45.0f, 45.0f),
    JOINT_PARAMS(JOINT_LEFT_HIP_ROLL, "left_hip_roll", 2, 0, 0, -25.0f, 45.0f),
    JOINT_PARAMS(JOINT_LEFT_HIP_PITCH, "left_hip_pitch", 3, 0, 0, -30.0f, 130.0f),
    JOINT_PARAMS(JOINT_LEFT_KNEE_PITCH, "left_knee_pitch", 4, 0, 0, -150.0f, 0.0f),
    JOINT_PARAMS(JOINT_LEFT_ANKLE_PITCH, "left_ankle_pitch", 5, 0, 0, -80.0f, 80.0f),
    JOINT_PARAMS(JOINT_LEFT_ANKLE_ROLL, "left_ankle_roll", 6, 0, 0, -30.0f, 30.0f),
    JOINT_PARAMS(JOINT_LEFT_SHOULDER_PITCH, "left_shoulder_pitch", 7, 0, 0, -150.0f, 150.0f),
    JOINT_PARAMS(JOINT_LEFT_SHOULDER_ROLL, "left_shoulder_roll", 8, 0, 0, -10.0f, 150.0f),
    JOINT_PARAMS(JOINT_LEFT_ELBOW_PITCH, "left_elbow_pitch", 9, 0, 0, -10.0f, 140.0f),
    JOINT_PARAMS(JOINT_HEAD_PAN, "head_pan", 10, 0, 0, -120.0f, 120.0f),
    JOINT_PARAMS(JOINT_RIGHT_HIP_YAW, "right_hip_yaw", 11, 1, 1, -45.0f, 45.0f),
    JOINT_PARAMS(JOINT_RIGHT_HIP_ROLL, "right_hip_roll", 12, 1, 1, -45.0f, 25.0f),
    JOINT_PARAMS(JOINT_RIGHT_HIP_PITCH, "right_hip_pitch", 13, 1, 0, -30.0f, 130.0f),
    JOINT_PARAMS(JOINT_RIGHT_KNEE_PITCH, "right_knee_pitch", 14, 1, 0, -150.0f, 0.0f),
    JOINT_PARAMS(JOINT_RIGHT_ANKLE_PITCH, "right_ankle_pitch", 15, 1, 0, -80.0f, 80.0f),
    JOINT_PARAMS(JOINT_RIGHT_ANKLE_ROLL, "right_ankle_roll", 16, 1, 1, -30.0f, 30.0f),
    JOINT_PARAMS(JOINT_RIGHT_SHOULDER_PITCH, "right_shoulder_pitch", 17, 1, 0, -150.0f, 150.0f),
    JOINT_PARAMS(JOINT_RIGHT_SHOULDER_ROLL, "right_shoulder_roll", 18, 1, 1, -150.0f, 10.0f),
    JOINT_PARAMS(JOINT_RIGHT_ELBOW_PITCH, "right_elbow_pitch", 19, 1, 0, -10.0f, 140.0f),
    JOINT_PARAMS(JOINT_HEAD_TILT, "head_tilt", 20, 1, 0, -40.0f, 60.0f),
    JOINT_PARAMS(JOINT_WAIST_YAW, "waist_yaw", 21, 1, 0, -60.0f, 60.0f),
};

typedef char joint_params_cover_every_joint[
    (sizeof joint_params / sizeof joint_params[0] == 6u * JOINT_COUNT) ? 1 : -1];

/* The standing pose: knees bent 30 degrees, hip and ankle pitch half of that each so that the
 * torso stays upright over flat feet (equal thigh and shank), elbows bent, arms slightly out.
 * The simulated body starts in the same pose (simbody.joints.standing_pose). */
static float knee_bend_deg;

static const param_def_t pose_params[] = {
    PARAM_F32("robot.stand_knee_bend_deg", knee_bend_deg, 0.0f, 90.0f, 30.0f,
              PARAM_FLAG_PERSISTENT, "deg", "Knee bend of the standing (hold) pose"),
};

void robot_config_init(void)
{
    (void)PARAM_REGISTER_TABLE(joint_params);
    (void)param_register(&pose_params[0]);
    robot_config_update_pose();
}

void robot_config_update_pose(void)
{
    float b = 0.5f * knee_bend_deg * RAD_PER_DEG;
    unsigned i;
    for (i = 0; i < JOINT_COUNT; i++) {
        robot_hold_pose[i] = 0.0f;
    }
    robot_hold_pose[JOINT_LEFT_HIP_PITCH] = b;
    robot_hold_pose[JOINT_LEFT_KNEE_PITCH] = -2.0f * b;
    robot_hold_pose[JOINT_LEFT_ANKLE_PITCH] = b;
    robot_hold_pose[JOINT_RIGHT_HIP_PITCH] = b;
    robot_hold_pose[JOINT_RIGHT_KNEE_PITCH] = -2.0f * b;
    robot_hold_pose[JOINT_RIGHT_ANKLE_PITCH] = b;
    robot_hold_pose[JOINT_LEFT_ELBOW_PITCH] = 20.0f * RAD_PER_DEG;
    robot_hold_pose[JOINT_RIGHT_ELBOW_PITCH] = 20.0f * RAD_PER_DEG;
    robot_hold_pose[JOINT_LEFT_SHOULDER_ROLL] = 8.0f * RAD_PER_DEG;
    robot_hold_pose[JOINT_RIGHT_SHOULDER_ROLL] = -8.0f * RAD_PER_DEG;
}

static float clamp_to_limits(const robot_joint_config_t *j, float angle)
{
    float lo = j->min_deg * RAD_PER_DEG;
    float hi = j->max_deg * RAD_PER_DEG;
    /* NaN compares false everywhere: a broken target parks the joint at its lower limit
     * rather than sending garbage to the servo. */
    if (!(angle >= lo)) {
        angle = lo;
    }
    if (angle > hi) {
        angle = hi;
    }
    return angle;
}

uint16_t robot_rad_to_units(unsigned joint, float angle_rad)
{
    const robot_joint_config_t *j;
    float units;
    long rounded;
    if (joint >= JOINT_COUNT) {
        return (uint16_t)UNITS_CENTRE;
    }
    j = &robot_joints[joint];
    angle_rad = clamp_to_limits(j, angle_rad);
    if (j->reversed) {
        angle_rad = -angle_rad;
    }
    units = (float)(UNITS_CENTRE + j->offset_units) + angle_rad / RAD_PER_UNIT;
    rounded = (long)(units + (units >= 0.0f ? 0.5f : -0.5f));
    if (rounded < 0) {
        rounded = 0;
    }
    if (rounded > UNITS_MAX) {
        rounded = UNITS_MAX;
    }
    return (uint16_t)rounded;
}

float robot_load_fraction(unsigned joint, uint16_t raw)
{
    float load;
    if (joint >= JOINT_COUNT) {
        return 0.0f;
    }
    load = (float)(raw & 0x3FFu) / 1023.0f;
    if ((raw & 0x400u) != 0u) {
        load = -load;
    }
    return robot_joints[joint].reversed ? -load : load;
}

float robot_units_to_rad(unsigned joint, uint16_t units)
{
    const robot_joint_config_t *j;
    float angle;
    if (joint >= JOINT_COUNT) {
        return 0.0f;
    }
    j = &robot_joints[joint];
    angle = (float)((int32_t)units - UNITS_CENTRE - j->offset_units) * RAD_PER_UNIT;
    return j->reversed ? -angle : angle;
}
