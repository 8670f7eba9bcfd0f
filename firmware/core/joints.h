/*
 * joints.h - the humanoid's 21 joints and its support feet, shared by the robot layer, the
 * control blocks and the motion modules (here, below all three, so none reaches into another).
 *
 * The order is the wiring order of the simulated robot's joint table
 * (firmware_bridge/simbody/joints.py): bus 0 carries the left leg, left arm and head pan
 * (servo IDs 1-10), bus 1 the right leg, right arm, head tilt and waist yaw (IDs 11-21).
 * Angles are radians with the signs the leg IK uses: positive hip pitch swings the thigh
 * forward, negative knee pitch bends the knee.
 */
#ifndef FW_JOINTS_H
#define FW_JOINTS_H

typedef enum {
    JOINT_LEFT_HIP_YAW = 0,
    JOINT_LEFT_HIP_ROLL,
    JOINT_LEFT_HIP_PITCH,
    JOINT_LEFT_KNEE_PITCH,
    JOINT_LEFT_ANKLE_PITCH,
    JOINT_LEFT_ANKLE_ROLL,
    JOINT_LEFT_SHOULDER_PITCH,
    JOINT_LEFT_SHOULDER_ROLL,
    JOINT_LEFT_ELBOW_PITCH,
    JOINT_HEAD_PAN,
    JOINT_RIGHT_HIP_YAW,
    JOINT_RIGHT_HIP_ROLL,
    JOINT_RIGHT_HIP_PITCH,
    JOINT_RIGHT_KNEE_PITCH,
    JOINT_RIGHT_ANKLE_PITCH,
    JOINT_RIGHT_ANKLE_ROLL,
    JOINT_RIGHT_SHOULDER_PITCH,
    JOINT_RIGHT_SHOULDER_ROLL,
    JOINT_RIGHT_ELBOW_PITCH,
    JOINT_HEAD_TILT,
    JOINT_WAIST_YAW,
    JOINT_COUNT
} joint_id_t;

/* Which feet carry the robot, as the active motion module reports it (selects balance joints). */
typedef enum {
    SUPPORT_NONE = 0, /* fallen or airborne: no balance correction */
    SUPPORT_LEFT = 1,
    SUPPORT_RIGHT = 2,
    SUPPORT_BOTH = 3
} support_foot_t;

#endif /* FW_JOINTS_H */
