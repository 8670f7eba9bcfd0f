/*
 * special_action.h - the SpecialAction motion module: built-in keyframe actions by ID or name.
 *
 * Actions: stand up from lying on the front and on the back, kick with the left and right
 * foot, crouch. Requesting another module aborts the running action (it follows its abort
 * successors back to a stable pose) and the module becomes stable when the action has ended.
 */
#ifndef SPECIAL_ACTION_H
#define SPECIAL_ACTION_H

#include <stdint.h>

#include "keyframe.h"
#include "motion.h"

typedef enum {
    SA_STANDUP_FRONT = 0,
    SA_STANDUP_BACK = 1,
    SA_KICK_LEFT = 2,
    SA_KICK_RIGHT = 3,
    SA_CROUCH = 4,
    SA_COUNT = 5
} sa_id_t;

#define SA_NONE 0xFFu

typedef struct {
    uint8_t selected;   /* the action the next activation plays (sa_id_t) */
    uint8_t playing;    /* the action playing, or SA_NONE */
    uint32_t played;    /* actions finished since start */
    kf_player_t player;
} sa_state_t;

extern sa_state_t sa_state;
extern const motion_module_t sa_module;

/* The built-in action with this ID or name; 0 if there is none. */
const kf_action_t *sa_action(uint8_t id);
uint8_t sa_find(const char *name, uint8_t len);

/* Choose the action the module plays when it becomes active: 0, or -1 for a bad ID. */
int sa_select(uint8_t id);

#endif /* SPECIAL_ACTION_H */
