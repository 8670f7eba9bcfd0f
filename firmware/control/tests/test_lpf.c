/*
 * Unit tests of the fixed-point low-pass filter against a double-precision reference of the
 * same recursion: bounded error, no drift or bias thanks to the carried remainder, the step
 * response, and saturation at full scale.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "lpf.h"

/* Deterministic noise, so a failure reproduces. */
static uint32_t g_rng = 12345u;
static uint32_t next_rand(void)
{
    g_rng = g_rng * 1664525u + 1013904223u;
    return g_rng >> 8;
}

static void test_tracks_float_reference_within_one_count(void **state)
{
    const uint8_t ps[] = {0u, 16u, 32u, 48u, 56u, 60u, 63u};
    size_t k;
    (void)state;
    for (k = 0; k < sizeof ps; ++k) {
        lpf_t f;
        double ref = 512.0;
        double p = ps[k] / 64.0;
        double worst = 0.0;
        long i;
        lpf_init(&f, ps[k], 512u);
        for (i = 0; i < 200000; ++i) {
            /* A slow swing over the whole range plus noise. */
            long base = 512 + (long)(400.0 * sin((double)i / 5000.0));
            uint16_t in = (uint16_t)(base + (long)(next_rand() % 101u) - 50);
            double err;
            ref = in * (1.0 - p) + ref * p;
            err = fabs((double)lpf_step(&f, in) - ref);
            if (err > worst) {
                worst = err;
            }
        }
        assert_true(worst < 1.0);
    }
}

static void test_constant_input_settles_exactly(void **state)
{
    lpf_t f;
    int i;
    (void)state;
    lpf_init(&f, 60u, 0u);
    for (i = 0; i < 400; ++i) {
        lpf_step(&f, 1000u);
    }
    assert_int_equal(f.out, 1000u);
    assert_int_equal(f.rem, 0u);
    for (i = 0; i < 1000; ++i) {
        assert_int_equal(lpf_step(&f, 1000u), 1000u);
    }
    /* The same from above. */
    for (i = 0; i < 400; ++i) {
        lpf_step(&f, 3u);
    }
    assert_int_equal(f.out, 3u);
}

static void test_mean_is_preserved_no_drift(void **state)
{
    /* Input alternating 500/501 (mean 500.5): truncation without the carried remainder would
     * pull the mean down by up to a count; with it the mean is kept. */
    lpf_t f;
    long i;
    double sum = 0.0;
    const long n = 1000000;
    (void)state;
    lpf_init(&f, 56u, 500u);
    for (i = 0; i < 1000; ++i) {
        lpf_step(&f, (uint16_t)(500 + (i & 1)));
    }
    for (i = 0; i < n; ++i) {
        sum += lpf_step(&f, (uint16_t)(500 + (i & 1)));
    }
    assert_true(fabs(sum / (double)n - 500.5) < 0.02);
}

static void test_step_response_time_constant(void **state)
{
    lpf_t f;
    double p = 56.0 / 64.0;
    /* The exact filter reaches 1 - 1/e of a step after -1/ln(p) steps. */
    int tau = (int)ceil(-1.0 / log(p));
    int i;
    int reached = -1;
    (void)state;
    lpf_init(&f, 56u, 0u);
    for (i = 1; i <= 200; ++i) {
        if (lpf_step(&f, 1000u) >= 632u && reached < 0) {
            reached = i;
        }
    }
    assert_true(reached >= tau - 1 && reached <= tau + 1);
    assert_int_equal(f.out, 1000u);
}

static void test_saturates_at_full_scale(void **state)
{
    lpf_t f;
    int i;
    (void)state;
    lpf_init(&f, 63u, 0xFFFFu);
    assert_int_equal(f.out, LPF_INPUT_MAX);
    for (i = 0; i < 5000; ++i) {
        assert_true(lpf_step(&f, 0xFFFFu) <= LPF_INPUT_MAX);
    }
    assert_int_equal(f.out, LPF_INPUT_MAX);
    lpf_init(&f, 63u, 0u);
    for (i = 0; i < 5000; ++i) {
        assert_true(lpf_step(&f, 1023u) <= LPF_INPUT_MAX);
    }
    assert_int_equal(f.out, LPF_INPUT_MAX);
    for (i = 0; i < 5000; ++i) {
        lpf_step(&f, 0u);
    }
    assert_int_equal(f.out, 0u);
}

static void test_p_is_clamped_and_zero_passes_through(void **state)
{
    lpf_t f;
    (void)state;
    lpf_init(&f, 64u, 100u);
    assert_int_equal(f.p_q6, 63u);
    lpf_set_p(&f, 255u);
    assert_int_equal(f.p_q6, 63u);
    /* p = 63/64 still moves: one step towards 1000 from 100. */
    assert_true(lpf_step(&f, 1000u) > 100u);
    lpf_set_p(&f, 0u);
    assert_int_equal(lpf_step(&f, 777u), 777u);
    assert_int_equal(f.out, 777u);
}

static void test_step_all_matches_single_filters(void **state)
{
    lpf_t bank[6];
    lpf_t single[6];
    uint16_t in[6];
    int i;
    int c;
    (void)state;
    for (c = 0; c < 6; ++c) {
        lpf_init(&bank[c], (uint8_t)(10 * c), 512u);
        lpf_init(&single[c], (uint8_t)(10 * c), 512u);
    }
    for (i = 0; i < 1000; ++i) {
        for (c = 0; c < 6; ++c) {
            in[c] = (uint16_t)(next_rand() % 1024u);
            lpf_step(&single[c], in[c]);
        }
        lpf_step_all(bank, in, 6u);
        for (c = 0; c < 6; ++c) {
            assert_int_equal(bank[c].out, single[c].out);
            assert_int_equal(bank[c].rem, single[c].rem);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tracks_float_reference_within_one_count),
        cmocka_unit_test(test_constant_input_settles_exactly),
        cmocka_unit_test(test_mean_is_preserved_no_drift),
        cmocka_unit_test(test_step_response_time_constant),
        cmocka_unit_test(test_saturates_at_full_scale),
        cmocka_unit_test(test_p_is_clamped_and_zero_passes_through),
        cmocka_unit_test(test_step_all_matches_single_filters),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
