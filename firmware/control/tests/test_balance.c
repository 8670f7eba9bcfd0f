/*
 * Unit tests of the balance PIDs: the three terms against hand-computed values, anti-windup,
 * NaN immunity, and the joint selection by support foot.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "balance.h"

static void test_pid_terms(void **state)
{
    balance_pid_t c;
    (void)state;
    memset(&c, 0, sizeof c);
    c.kp = 0.5f;
    c.ki = 2.0f;
    c.kd = 0.01f;
    c.i_limit = 1.0f;
    (void)balance_pid_step(&c, 0.2f, 0.2f * 0.01f, 0.01f, 1.0f);
    /* p = 0.1, E = 0.002 -> i = 0.004, d = 0.01 * 0.2 / 0.01 = 0.2 */
    assert_float_equal(c.p, 0.1f, 1e-6);
    assert_float_equal(c.i, 0.004f, 1e-6);
    assert_float_equal(c.d, 0.2f, 1e-6);
    assert_float_equal(c.output, 0.304f, 1e-6);
    (void)balance_pid_step(&c, 0.2f, 0.2f * 0.01f, 0.01f, 1.0f);
    assert_float_equal(c.d, 0.0f, 1e-6);
    assert_float_equal(c.i, 0.008f, 1e-6);
    (void)balance_pid_step(&c, NAN, NAN * 0.01f, 0.01f, 1.0f);
    assert_true(isfinite(c.output) && isfinite(c.integral));
}

static void test_integral_is_bounded(void **state)
{
    balance_pid_t c;
    int i;
    (void)state;
    memset(&c, 0, sizeof c);
    c.ki = 1.0f;
    c.i_limit = 0.05f;
    for (i = 0; i < 10000; i++) {
        (void)balance_pid_step(&c, 1.0f, 1.0f * 0.01f, 0.01f, 1.0f);
    }
    assert_float_equal(c.i, 0.05f, 1e-6);
    assert_float_equal(c.output, 0.05f, 1e-6);
}

/* Rates of 0.5 rad/s (both axes, or roll only) at a level tilt. */
static const balance_input_t both_rates = {0.5f, 0.5f, 0.0f, 0.0f, 0.0f};
static const balance_input_t roll_rate = {0.5f, 0.0f, 0.0f, 0.0f, 0.0f};

/* The integral follows the fused tilt's change, the right way round across +-pi. */
static void test_integral_follows_the_tilt(void **state)
{
    float t[JOINT_COUNT];
    balance_input_t in = {0.0f, 0.0f, 0.1f, -0.2f, 0.0f};
    (void)state;
    balance_reset();
    balance_state.enabled = 1;
    balance_state.output_limit = 1.0f;
    balance_state.i_limit = 10.0f; /* the anti-windup bound far away */
    balance_state.pid[BALANCE_ANKLE_ROLL].ki = 1.0f;
    balance_state.pid[BALANCE_ANKLE_PITCH].ki = 1.0f;
    balance_process(SUPPORT_BOTH, &in, t); /* the first cycle only takes the reference */
    assert_float_equal(balance_state.pid[BALANCE_ANKLE_ROLL].integral, 0.0f, 0.0);
    in.roll = 0.15f;
    in.pitch = -0.1f;
    balance_process(SUPPORT_BOTH, &in, t);
    assert_float_equal(balance_state.pid[BALANCE_ANKLE_ROLL].integral, -0.05f, 1e-6);
    assert_float_equal(balance_state.pid[BALANCE_ANKLE_PITCH].integral, -0.1f, 1e-6);
    assert_float_equal(balance_state.pid[BALANCE_ANKLE_ROLL].i, -0.05f, 1e-6);
    in.roll = 3.1f;
    balance_process(SUPPORT_BOTH, &in, t);
    in.roll = -3.1f; /* 0.083 rad further on, not 6.2 back */
    balance_process(SUPPORT_BOTH, &in, t);
    assert_float_equal(balance_state.pid[BALANCE_ANKLE_ROLL].integral,
                       -0.05f - (3.1f - 0.15f) - (6.2831853f - 6.2f), 1e-4);
    balance_process(SUPPORT_NONE, &in, t); /* reset: the next support starts anew */
    in.roll = 0.0f;
    balance_process(SUPPORT_BOTH, &in, t);
    assert_float_equal(balance_state.pid[BALANCE_ANKLE_ROLL].integral, 0.0f, 0.0);
}

static int changed(const float *t, unsigned j)
{
    return fabsf(t[j]) > 1e-6f;
}

static void test_joints_by_support_foot(void **state)
{
    float t[JOINT_COUNT];
    (void)state;
    balance_reset();
    balance_state.enabled = 1;
    balance_state.output_limit = 0.2f;
    {
        unsigned g;
        for (g = 0; g < BALANCE_GROUP_COUNT; g++) {
            balance_state.pid[g].kp = 0.1f;
        }
    }
    memset(t, 0, sizeof t);
    balance_process(SUPPORT_BOTH, &both_rates, t);
    assert_true(changed(t, JOINT_LEFT_ANKLE_PITCH) && changed(t, JOINT_RIGHT_ANKLE_PITCH));
    assert_true(changed(t, JOINT_LEFT_HIP_ROLL) && changed(t, JOINT_RIGHT_HIP_ROLL));
    assert_true(changed(t, JOINT_LEFT_SHOULDER_PITCH) && changed(t, JOINT_RIGHT_SHOULDER_ROLL));
    assert_float_equal(t[JOINT_LEFT_ANKLE_PITCH], -0.05f, 1e-6); /* e = -rate */
    assert_false(changed(t, JOINT_LEFT_KNEE_PITCH) || changed(t, JOINT_HEAD_TILT));

    memset(t, 0, sizeof t);
    balance_process(SUPPORT_LEFT, &both_rates, t);
    assert_true(changed(t, JOINT_LEFT_ANKLE_ROLL) && changed(t, JOINT_LEFT_HIP_PITCH));
    assert_false(changed(t, JOINT_RIGHT_ANKLE_ROLL) || changed(t, JOINT_RIGHT_HIP_PITCH));
    assert_true(changed(t, JOINT_LEFT_SHOULDER_PITCH) && changed(t, JOINT_RIGHT_SHOULDER_PITCH));

    memset(t, 0, sizeof t);
    balance_process(SUPPORT_RIGHT, &both_rates, t);
    assert_true(changed(t, JOINT_RIGHT_ANKLE_PITCH));
    assert_false(changed(t, JOINT_LEFT_ANKLE_PITCH));

    memset(t, 0, sizeof t);
    balance_process(SUPPORT_NONE, &both_rates, t);
    {
        unsigned j;
        for (j = 0; j < JOINT_COUNT; j++) {
            assert_false(changed(t, j));
        }
    }
    assert_float_equal(balance_state.pid[BALANCE_ANKLE_PITCH].output, 0.0f, 0.0);

    balance_state.enabled = 0;
    memset(t, 0, sizeof t);
    balance_process(SUPPORT_BOTH, &both_rates, t);
    assert_false(changed(t, JOINT_LEFT_ANKLE_PITCH));
}

/* A leg that stops supporting loses its correction over fade_ms, not in one cycle. */
static void test_leg_correction_fades_with_the_support(void **state)
{
    float t[JOINT_COUNT];
    float previous;
    unsigned cycle;
    (void)state;
    balance_reset();
    balance_state.enabled = 1;
    balance_state.output_limit = 0.2f;
    balance_state.fade_ms = 50.0f; /* 5 cycles */
    balance_state.pid[BALANCE_ANKLE_ROLL].kp = 0.1f;
    for (cycle = 0; cycle < 10u; cycle++) {
        memset(t, 0, sizeof t);
        balance_process(SUPPORT_BOTH, &roll_rate, t);
    }
    assert_float_equal(t[JOINT_RIGHT_ANKLE_ROLL], -0.05f, 1e-6);
    previous = t[JOINT_RIGHT_ANKLE_ROLL];
    for (cycle = 0; cycle < 5u; cycle++) {
        memset(t, 0, sizeof t);
        balance_process(SUPPORT_LEFT, &roll_rate, t);
        /* Fading: each cycle a fifth less, never a jump to 0 before the fifth cycle. */
        assert_float_equal(t[JOINT_RIGHT_ANKLE_ROLL], -0.05f * (4.0f - (float)cycle) / 5.0f,
                           1e-6);
        assert_true(fabsf(t[JOINT_RIGHT_ANKLE_ROLL] - previous) <= 0.0101f);
        previous = t[JOINT_RIGHT_ANKLE_ROLL];
        assert_float_equal(t[JOINT_LEFT_ANKLE_ROLL], -0.05f, 1e-6);
    }
    assert_float_equal(balance_state.leg_weight[1], 0.0f, 1e-6);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pid_terms),
        cmocka_unit_test(test_integral_is_bounded),
        cmocka_unit_test(test_integral_follows_the_tilt),
        cmocka_unit_test(test_joints_by_support_foot),
        cmocka_unit_test(test_leg_correction_fades_with_the_support),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
