/*
 * ik.h - geometric inverse and forward kinematics of one leg (the thesis's formulas).
 *
 * Frame: the hip joint centre, x forward, y left, z up; the foot target is the ankle joint
 * centre and the foot's yaw. The leg is hip yaw, hip roll, hip pitch, knee pitch, ankle pitch,
 * ankle roll with equal thigh and shank (segment length l). The ankle angles keep the sole
 * parallel to the hip's yaw frame, i.e. flat on level ground. Signs follow joints.h:
 * positive hip pitch swings the thigh forward, negative knee pitch bends the knee, positive
 * roll moves the foot to +y.
 *
 * A target the leg cannot reach is never an error that produces NaN: it is clamped to the
 * nearest reachable one (leg fully stretched, knee at its bend limit, roll at its limit) and
 * flagged, so the motion module can report it and the servos get finite angles.
 */
#ifndef IK_H
#define IK_H

#include <stdint.h>

typedef struct {
    float x;   /* m, forward */
    float y;   /* m, left */
    float z;   /* m, up: negative, the foot is below the hip */
    float yaw; /* rad, about z */
} ik_foot_t;

typedef struct {
    float hip_yaw;
    float hip_roll;
    float hip_pitch;
    float knee_pitch;
    float ankle_pitch;
    float ankle_roll;
} ik_leg_t;

/* Result flags of ik_leg (0 = reached exactly). */
#define IK_CLAMPED_FAR 0x01u   /* farther than the stretched leg: straight knee */
#define IK_CLAMPED_NEAR 0x02u  /* closer than the knee's bend limit allows */
#define IK_CLAMPED_ROLL 0x04u  /* sideways beyond the hip roll limit */
#define IK_CLAMPED_YAW 0x08u   /* yaw beyond the hip yaw limit */
#define IK_BAD_INPUT 0x10u     /* a NaN or infinite coordinate: the leg stays straight at 0 */

#define IK_BETA_MAX 1.20f      /* rad: half the largest knee bend (the knee stops at 137 deg) */
#define IK_ROLL_MAX 0.75f      /* rad: hip roll limit */
#define IK_YAW_MAX 0.78f       /* rad: hip yaw limit (45 deg) */

/* Joint angles for a foot target; returns IK_* flags (0 when exact). */
uint8_t ik_leg(const ik_foot_t *foot, float segment, ik_leg_t *out);

/* The ankle position and foot yaw the hip and knee angles put the foot at. */
void ik_forward(const ik_leg_t *leg, float segment, ik_foot_t *out);

#endif /* IK_H */
