/*
 * The fixed-point low-pass filter with carried remainder (see lpf.h).
 */
#include "lpf.h"

static uint16_t clamp_input(uint16_t v)
{
    return (v > LPF_INPUT_MAX) ? (uint16_t)LPF_INPUT_MAX : v;
}

static uint8_t clamp_p(uint8_t p_q6)
{
    return (p_q6 >= LPF_ONE) ? (uint8_t)(LPF_ONE - 1u) : p_q6;
}

void lpf_init(lpf_t *f, uint8_t p_q6, uint16_t initial)
{
    f->out = clamp_input(initial);
    f->rem = 0u;
    f->p_q6 = clamp_p(p_q6);
}

void lpf_set_p(lpf_t *f, uint8_t p_q6)
{
    f->p_q6 = clamp_p(p_q6);
}

uint16_t lpf_step(lpf_t *f, uint16_t in)
{
    /* At most 1023 * 64 + 63 = 65535: fits the 32-bit accumulator with room to spare. */
    uint32_t acc = (uint32_t)clamp_input(in) * (LPF_ONE - f->p_q6) + (uint32_t)f->out * f->p_q6 +
                   f->rem;
    f->out = (uint16_t)(acc >> LPF_FRAC_BITS);
    f->rem = (uint8_t)(acc & (LPF_ONE - 1u));
    return f->out;
}

void lpf_step_all(lpf_t *filters, const uint16_t *inputs, unsigned count)
{
    unsigned i;
    for (i = 0u; i < count; ++i) {
        (void)lpf_step(&filters[i], inputs[i]);
    }
}
