/*
 * head_reflex.h - protect the head in a fall: accelerometer tilt against a threshold with
 * hysteresis, above every motion module, right before servo output.
 *
 * The tilt is the angle between the (low-passed) measured acceleration and the body's up
 * axis. The reflex fires when the tilt exceeds reflex.on_deg, or the acceleration magnitude
 * drops below reflex.freefall_g (falling bodies feel less than 1 g); it releases only after the
 * tilt has stayed below reflex.off_deg for reflex.release_ms. While it is active the head is
 * held in the safe pose (chin to the chest, facing forward) whatever the modules ask.
 */
#ifndef HEAD_REFLEX_H
#define HEAD_REFLEX_H

#include <stdint.h>

typedef struct {
    uint8_t enabled;
    float on_deg, off_deg;      /* thresholds of the hysteresis */
    float freefall_g;
    uint16_t release_ms;
    float filter;               /* low-pass factor of the accelerations per cycle, 0..1 */
    float safe_tilt_deg;
    float acc[3];               /* filtered accelerations, g */
    float tilt_deg;
    float magnitude_g;
    uint8_t active;
    uint16_t calm_ms;           /* time the tilt has been below off_deg while active */
    uint32_t triggers;          /* times it fired since start */
    uint32_t fired_cycle;       /* motion cycle of the last trigger */
} head_reflex_state_t;

extern head_reflex_state_t head_reflex_state;

/* Register the parameters (and set their defaults); returns how many were refused. */
unsigned head_reflex_register_params(void);
void head_reflex_reset(void);
/* One cycle: accelerations (g), the cycle counter, and the targets to override. */
void head_reflex_process(const float accel_g[3], uint32_t cycle, float *targets);

#endif /* HEAD_REFLEX_H */
