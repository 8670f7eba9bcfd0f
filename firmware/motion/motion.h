/*
 * motion.h - the motion module framework and the motion pipeline of one control cycle.
 *
 * One module is active at a time (stand, walk, special action). A PC command only *requests*
 * another module; the active one is asked to stop and decides when it is stable (back in a
 * standing pose), and only then the requested module takes over. Every cycle runs, in order:
 * sensor adapter, attitude filter, head path (sets the head), the active module (may override
 * the head), balance, head reflex (above everything, right before servo output), output
 * adapter. All state lives in the global motion_state so the workbench can watch it.
 */
#ifndef MOTION_H
#define MOTION_H

#include <stdint.h>

#include "joints.h"

#define MOTION_DT_S 0.01f
#define MOTION_DT_MS 10u

typedef enum {
    MOTION_NONE = 0,
    MOTION_STAND = 1,
    MOTION_WALK = 2,
    MOTION_SPECIAL = 3,
    MOTION_MODULE_COUNT = 4
} motion_module_id_t;

/* What a module produces each cycle besides the joint targets. */
typedef struct {
    float *targets;          /* JOINT_COUNT angles, rad: holds last cycle's values on entry */
    support_foot_t support;  /* which feet carry the robot (selects the balance joints) */
    uint8_t head_override;   /* the module set the head itself this cycle */
} motion_frame_t;

typedef struct {
    const char *name;
    void (*init)(const float *current);      /* becomes active; current = last targets */
    void (*process)(motion_frame_t *frame);  /* every cycle while active */
    void (*request_stop)(void);              /* another module was requested */
    int (*stable)(void);                     /* non-zero: another module may take over now */
} motion_module_t;

typedef struct {
    uint8_t active;         /* motion_module_id_t */
    uint8_t requested;      /* motion_module_id_t, == active when no change is pending */
    uint8_t phase;          /* the active module's own phase, see each module */
    uint8_t support;        /* support_foot_t reported this cycle */
    uint8_t head_override;
    uint8_t estop;          /* emergency stop latched: torque off until torque on */
    uint8_t restart;        /* restart the active module (a new special action) when stable */
    uint32_t switches;      /* module changes since start */
    uint32_t cycles;
} motion_state_t;

extern motion_state_t motion_state;
/* The pipeline's joint targets after the active module, before balance and reflex. */
extern float motion_targets[JOINT_COUNT];

/* Register parameters, the command handler and the cycle hook; start with MOTION_STAND. */
void motion_init(void);

/* Register every motion and control parameter; returns how many the registry refused. */
unsigned motion_register_params(void);

/* Initialise state and modules (after the parameters; motion_init calls it). */
void motion_reset(void);

/* One control cycle of the whole pipeline (the registered hook). */
void motion_cycle(void);

/* Ask for another module; 0 on success, -1 for an unknown ID. */
int motion_request(uint8_t module);

/* Emergency stop: torque off and no module until motion_set_torque(1). */
void motion_emergency_stop(void);
void motion_set_torque(uint8_t on);

/* The standing pose the modules start from and return to. */
void motion_standing_pose(float *targets);

#endif /* MOTION_H */
