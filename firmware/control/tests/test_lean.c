/*
 * Unit tests of the lean against a lasting side push: integration of the filtered load, the
 * limit, the rate gate, the leak back to upright, NaN immunity, and how balance applies it
 * (a parallelogram sway of both legs, only while standing on both feet).
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "balance.h"
#include "lean.h"
#include "param.h"

static int setup(void **state)
{
    (void)state;
    param_init();
    assert_int_equal(balance_register_params(), 0);
    balance_reset();
    return 0;
}

static void test_a_lasting_load_is_integrated_up_to_the_limit(void **state)
{
    int i;
    float first;
    (void)state;
    lean_state.filter_ms = 10.0f; /* one cycle: the load passes unfiltered */
    lean_state.leak_ms = 60000.0f;
    first = lean_step(0.1f, 0.0f, 1);
    /* gain 2 rad/s per unit load: 0.1 x 2 x 0.01 s, less a leak of 1/6000 of nothing */
    assert_float_equal(first, 0.002f, 1e-6);
    for (i = 0; i < 99; i++) {
        (void)lean_step(0.1f, 0.0f, 1);
    }
    assert_float_equal(lean_state.sway, 0.2f, 0.002f); /* one second: 0.2 rad */
    for (i = 0; i < 1000; i++) {
        (void)lean_step(0.1f, 0.0f, 1);
    }
    assert_float_equal(lean_state.sway, lean_state.limit, 1e-6);
    for (i = 0; i < 3000; i++) {
        (void)lean_step(-0.1f, 0.0f, 1);
    }
    assert_float_equal(lean_state.sway, -lean_state.limit, 1e-6);
}

static void test_the_load_is_low_passed(void **state)
{
    int i;
    (void)state;
    /* 300 ms: after one time constant the filter holds 1 - 1/e of a step */
    for (i = 0; i < 30; i++) {
        (void)lean_step(1.0f, 0.0f, 1);
    }
    assert_float_equal(lean_state.load, 1.0f - expf(-1.0f), 0.01f);
}

static void test_a_rocking_body_integrates_nothing(void **state)
{
    int i;
    (void)state;
    for (i = 0; i < 100; i++) {
        (void)lean_step(0.2f, i % 2 ? 0.5f : -0.5f, 1); /* above the 0.2 rad/s gate */
    }
    assert_false(lean_state.active);
    assert_float_equal(lean_state.sway, 0.0f, 1e-9);
    (void)lean_step(0.2f, 0.1f, 1);
    assert_true(lean_state.active && lean_state.sway > 0.0f);
}

static void test_the_sway_leaks_back_to_upright(void **state)
{
    int i;
    float held;
    (void)state;
    lean_state.sway = 0.2f;
    for (i = 0; i < 500; i++) { /* 5 s standing with no load: one leak time constant */
        (void)lean_step(0.0f, 0.0f, 1);
    }
    held = lean_state.sway;
    assert_float_equal(held, 0.2f * expf(-1.0f), 0.005f);
    for (i = 0; i < 50; i++) { /* 0.5 s walking: ten times faster, again one time constant */
        (void)lean_step(0.0f, 0.0f, 0);
    }
    assert_false(lean_state.active);
    assert_float_equal(lean_state.sway, held * expf(-1.0f), 0.005f);
}

static void test_nan_inputs_leave_it_finite(void **state)
{
    int i;
    (void)state;
    for (i = 0; i < 10; i++) {
        (void)lean_step(NAN, NAN, 1);
        (void)lean_step(0.3f, NAN, 1);
    }
    assert_true(isfinite(lean_state.sway) && isfinite(lean_state.load));
    assert_float_equal(lean_state.sway, 0.0f, 1e-9); /* a NaN rate passes no gate */
}

static void run_balance(support_foot_t support, float load, int cycles, float *t)
{
    balance_input_t in = {0.0f, 0.0f, 0.0f, 0.0f, 0.0f};
    int i;
    in.ankle_roll_load = load;
    for (i = 0; i < cycles; i++) {
        memset(t, 0, sizeof(float) * JOINT_COUNT);
        balance_process(support, &in, t);
    }
}

static void test_balance_sways_both_legs_as_a_parallelogram_while_standing(void **state)
{
    float t[JOINT_COUNT];
    (void)state;
    run_balance(SUPPORT_BOTH, 0.1f, 100, t);
    assert_true(lean_state.sway > 0.05f);
    assert_float_equal(t[JOINT_LEFT_HIP_ROLL], -lean_state.sway, 1e-6);
    assert_float_equal(t[JOINT_RIGHT_HIP_ROLL], -lean_state.sway, 1e-6);
    assert_float_equal(t[JOINT_LEFT_ANKLE_ROLL], lean_state.sway, 1e-6);
    assert_float_equal(t[JOINT_RIGHT_ANKLE_ROLL], lean_state.sway, 1e-6);
    /* One foot down: no more integration, the sway returns. */
    {
        float before = lean_state.sway;
        run_balance(SUPPORT_LEFT, 0.1f, 10, t);
        assert_false(lean_state.active);
        assert_true(lean_state.sway < before);
    }
    /* Off its feet or balance off: gone at once. */
    run_balance(SUPPORT_NONE, 0.1f, 1, t);
    assert_float_equal(lean_state.sway, 0.0f, 1e-9);
    run_balance(SUPPORT_BOTH, 0.1f, 100, t);
    balance_state.enabled = 0;
    run_balance(SUPPORT_BOTH, 0.1f, 1, t);
    assert_float_equal(lean_state.sway, 0.0f, 1e-9);
    assert_float_equal(t[JOINT_LEFT_HIP_ROLL], 0.0f, 1e-9);
}

static void test_no_lean_until_both_legs_carry_their_correction(void **state)
{
    float t[JOINT_COUNT];
    (void)state;
    /* The legs' weights fade in over balance.fade_ms (120 ms): 11 cycles of 10 ms are not
     * enough, 13 are. */
    run_balance(SUPPORT_BOTH, 0.1f, 11, t);
    assert_float_equal(lean_state.sway, 0.0f, 1e-9);
    run_balance(SUPPORT_BOTH, 0.1f, 2, t);
    assert_true(lean_state.sway > 0.0f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_a_lasting_load_is_integrated_up_to_the_limit, setup),
        cmocka_unit_test_setup(test_the_load_is_low_passed, setup),
        cmocka_unit_test_setup(test_a_rocking_body_integrates_nothing, setup),
        cmocka_unit_test_setup(test_the_sway_leaks_back_to_upright, setup),
        cmocka_unit_test_setup(test_nan_inputs_leave_it_finite, setup),
        cmocka_unit_test_setup(test_balance_sways_both_legs_as_a_parallelogram_while_standing,
                               setup),
        cmocka_unit_test_setup(test_no_lean_until_both_legs_carry_their_correction, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
