/*
 * stand.h - the Stand motion module: move to the standing pose and hold it.
 *
 * The pose every other module starts from and returns to; the module is stable as soon as the
 * pose is reached, so any requested module may take over from it then.
 */
#ifndef STAND_H
#define STAND_H

#include "motion.h"

typedef struct {
    float progress;               /* 0..1 of the way from the entry pose to the standing pose */
    float from[JOINT_COUNT];
} stand_state_t;

extern stand_state_t stand_state;
extern const motion_module_t stand_module;

unsigned stand_register_params(void);

#endif /* STAND_H */
