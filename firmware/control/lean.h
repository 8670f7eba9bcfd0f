/*
 * lean.h - lean into a lasting side push: the ankles' roll load moves the body over the feet.
 *
 * A hand leaning on a standing robot's side is carried by the ankles: their roll servos' load
 * is the moment the push exerts about the feet. The gyro sees nothing of it until a foot
 * lifts, and then the robot is already tipping about one foot's outer edge. This controller
 * integrates the summed ankle-roll load (low-passed: the servos' load jumps with every
 * correction) into a sideways lean of the body over the feet, a parallelogram sway (both hip
 * rolls by -sway, both ankle rolls by +sway: the torso stays level, the feet flat), until the
 * ankles carry no moment: the centre of mass then sits on the pusher's side of the feet and
 * the push's moment is balanced by gravity's instead of by the feet's edge. It integrates
 * only while the robot stands on both feet (the caller says so) and rolls slower than the
 * rate gate (a shove's rocking is not a lasting push); otherwise, and slowly always, the
 * sway leaks back to upright. Signs: a positive sway moves the body to +y (left); a push
 * toward -y loads the ankle rolls positively, so the gain is positive.
 */
#ifndef LEAN_H
#define LEAN_H

#include <stdint.h>

typedef struct {
    float gain;       /* parameter: rad/s of sway per unit of summed load */
    float filter_ms;  /* parameter: time constant of the load's low-pass */
    float limit;      /* parameter: largest sway, rad */
    float leak_ms;    /* parameter: time constant of the return to upright while standing */
    float rate_gate;  /* parameter: rad/s of roll rate above which nothing is integrated */
    float load;       /* the summed ankle-roll load, low-passed (fractions of servo torque) */
    float sway;       /* rad: the lean now */
    uint8_t active;   /* integrating this cycle */
} lean_state_t;

extern lean_state_t lean_state;

/* Register the parameters (and set their defaults); returns how many were refused. */
unsigned lean_register_params(void);
void lean_reset(void);

/* One cycle: the summed ankle-roll load, the roll rate (rad/s) and whether the robot stands on
 * both feet; returns the sway (rad). A NaN load or rate counts as no load and no motion. */
float lean_step(float ankle_roll_load, float roll_rate, int standing);

#endif /* LEAN_H */
