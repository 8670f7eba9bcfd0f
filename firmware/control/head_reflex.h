/*
 * head_reflex.h - protect the head in a fall: accelerometer tilt against a threshold with
 * hysteresis, above every motion module, right before servo output.
 *
 * The tilt is the angle between the (low-passed) measured acceleration and the body's up
 * axis, or, with reflex.use_attitude (the default), the tilt of the attitude filter, which
 * fuses the same accelerometers with the gyros and so ignores the jolts of walking. The
 * reflex fires when the tilt plus its growth rate times reflex.lead_ms exceeds reflex.on_deg
 * (a look-ahead, so that the head is safe before the impact), or when the acceleration
 * magnitude stays below reflex.freefall_g for reflex.freefall_ms (falling bodies feel less
 * than 1 g); it releases only after the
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
    uint8_t use_attitude;       /* parameter: judge the fused tilt (head_reflex_set_attitude) */
    float lead_ms;              /* parameter: look-ahead along the tilt rate */
    float freefall_ms;          /* parameter: how long free fall must last */
    float roll, pitch;          /* rad: fused attitude of this cycle */
    float roll_rate, pitch_rate;/* rad/s */
    float tilt_rate_deg_s;      /* how fast the judged tilt grows */
    float predicted_deg;        /* tilt + tilt_rate x lead: what is compared with on_deg */
    uint16_t freefall_cycles;   /* cycles the magnitude has been below freefall_g */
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
/* The attitude filter's estimate for this cycle (used when reflex.use_attitude is on). */
void head_reflex_set_attitude(float roll, float pitch, float roll_rate, float pitch_rate);
/* One cycle: accelerations (g), the cycle counter, and the targets to override. */
void head_reflex_process(const float accel_g[3], uint32_t cycle, float *targets);

#endif /* HEAD_REFLEX_H */
