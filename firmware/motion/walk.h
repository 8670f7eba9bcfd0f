/*
 * walk.h - the omnidirectional Walk module of the thesis.
 *
 * Each foot's offset from its standing place (x, y, yaw) follows the gait phase: during its
 * swing the foot moves from where it lifted off to its landing place along a precomputed
 * factor table (a smooth 0 -> 1 progress curve) and lifts by stepHeight along another; while it
 * supports, it moves back under the body at the body's speed. The hips sway sideways along the
 * ZMP table: within one step the centre of mass follows
 *     y(t) = C (e^{kt} + e^{-kt}) + y_zmp,  C = -y_zmp / (e^{kT/2} + e^{-kT/2}),  k = sqrt(g/h),
 * t from -T/2 to T/2 of the step, y_zmp = hipSideAmplitude at the support foot, so the ZMP sits
 * on the support foot for the whole step and y is 0 at the step changes. The foot targets go
 * through the leg IK.
 *
 * Two parameter sets (walk.x.* for walking along X, walk.y.* along Y) are interpolated by the
 * commanded direction, and the effective set follows that blend over walk.blend_steps steps;
 * the speed (vx, vy, vyaw) follows the command within walk.speed_steps steps, and the gait's
 * amplitude (sway, lift) ramps in over one step at the start and out at the stop. So every
 * change is continuous in position and velocity.
 */
#ifndef WALK_H
#define WALK_H

#include <stdint.h>

#include "ik.h"
#include "motion.h"

#define WALK_TABLE_SIZE 33u

/* One parameter set, in the thesis's units (ms, mm, deg). */
typedef struct {
    float time_per_step;             /* ms */
    float time_foot_has_been_down;   /* ms: double support at the start of a step */
    float time_foot_stays_down;      /* ms: double support at the end of a step */
    float step_length;               /* mm: largest forward step of the body */
    float step_width;                /* mm: largest sideways step of the body */
    float step_height;               /* mm: foot lift */
    float step_yaw;                  /* deg: largest turn per step */
    float hip_side_amplitude;        /* mm: ZMP offset y_zmp of the sway */
    float foot_side_amplitude;       /* mm: outward excursion of the swing foot */
    float foot_side_offset;          /* mm: feet further out than the hips */
    float forward_backward_discrepancy; /* largest backward step as a share of step_length */
} walk_set_t;

typedef enum {
    WALK_STANDING = 0,
    WALK_PREPARE = 1,    /* moving from the previous module's pose into the stance */
    WALK_STARTING = 2,
    WALK_WALKING = 3,
    WALK_STOPPING = 4
} walk_phase_t;

typedef struct {
    float x, y, yaw;     /* offset from the standing place: m, m, rad */
    float x0, y0, yaw0;  /* offset at lift-off */
    float lift;          /* m */
    uint8_t swinging;
} walk_foot_t;

typedef struct {
    uint8_t phase;            /* walk_phase_t */
    uint8_t stop_requested;
    uint8_t settled;          /* both feet home and no motion left (judged in double support) */
    uint8_t support;          /* support_foot_t */
    uint8_t ik_flags[2];      /* last IK result per leg (left, right) */
    float cmd_vx, cmd_vy, cmd_vyaw;  /* commanded: m/s, m/s, rad/s */
    float step_dx, step_dy, step_dyaw; /* current body motion per step: m, m, rad */
    float direction_y;        /* 0 walking along X ... 1 along Y */
    float gait_phase;         /* 0..1 over two steps; left foot swings in the first half */
    float amplitude;          /* 0..1: sway and lift ramp */
    float sway;               /* m: hip offset to the left */
    float prepare;            /* 0..1 progress of WALK_PREPARE */
    float table_kt;           /* k * stepTime the ZMP table was built for */
    uint32_t steps;
    walk_set_t eff;           /* the effective, blended parameter set */
    walk_foot_t foot[2];
    ik_foot_t target[2];      /* hip-frame ankle targets */
    float prepare_from[JOINT_COUNT];
} walk_state_t;

extern walk_state_t walk_state;
extern walk_set_t walk_set_x;
extern walk_set_t walk_set_y;
extern float walk_swing_table[WALK_TABLE_SIZE];
extern float walk_swing_slope_table[WALK_TABLE_SIZE];
extern float walk_lift_table[WALK_TABLE_SIZE];
extern float walk_zmp_table[WALK_TABLE_SIZE];
extern const motion_module_t walk_module;

/* Register the walk.* parameters (and set their defaults); returns how many were refused. */
unsigned walk_register_params(void);
void walk_reset(void);

/* Commanded velocity: m/s forward, m/s left, rad/s counter-clockwise; clamped to what the
 * parameters allow. */
void walk_set_velocity(float vx, float vy, float vyaw);
void walk_stop(void);

/* Table value at a normalised position 0..1 (linear interpolation). */
float walk_table(const float *table, float u);

#endif /* WALK_H */
