/*
 * First-order recursive low-pass filter for 10-bit ADC channels, in integer arithmetic as in
 * the Darmstadt Dribblers firmware (float was too slow on the SH2A):
 *
 *     out = in * (1 - p) + out_prev * p,   p = p_q6 / 64 (6 fractional bits)
 *
 * The division by 64 truncates; its remainder is carried into the next step instead of being
 * thrown away. Without the carry a constant input would leave the output stuck up to
 * p_q6/64 counts below it for ever; with it the output settles on the input exactly, the long-run
 * mean of the output equals that of the input, and the output stays within one count of the
 * exact (real-number) filter. Inputs above 1023 saturate to 1023, so no intermediate can
 * overflow even on a 16-bit int target (the accumulator is 32 bits).
 */
#ifndef LPF_H
#define LPF_H

#include <stdint.h>

#define LPF_FRAC_BITS 6u
#define LPF_ONE (1u << LPF_FRAC_BITS) /* p_q6 = 64 would be p = 1: a filter that never moves */
#define LPF_INPUT_MAX 1023u

typedef struct {
    uint16_t out;   /* filtered value, ADC counts */
    uint8_t rem;    /* remainder of the last division, carried (0..63) */
    uint8_t p_q6;   /* smoothing factor p in 1/64 units, 0..63 */
} lpf_t;

/* p_q6 is clamped to 0..63; the filter starts at initial (clamped to 0..1023). */
void lpf_init(lpf_t *f, uint8_t p_q6, uint16_t initial);
/* Changes p without disturbing the state (a tuning parameter may change at run time). */
void lpf_set_p(lpf_t *f, uint8_t p_q6);
uint16_t lpf_step(lpf_t *f, uint16_t in);
/* Filters count channels at once: filters[i] takes inputs[i]. */
void lpf_step_all(lpf_t *filters, const uint16_t *inputs, unsigned count);

#endif /* LPF_H */
