/*
 * Unit tests of the gyro drift compensation, including the measurement of its benefit: with a
 * constant gyro bias of 0.05 rad/s on a robot at rest, a balance I term (Ki = 1, fed as in
 * motion_cycle) integrates the bias without compensation, and stays near zero with it.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include <cmocka.h>

#include "attitude.h"
#include "balance.h"

#define BIAS 0.05f

/* A fresh filter: mode, gains and realignment as given; accelerometers trusted within 1 g +-
 * 0.15 g, the learned bias within 0.1 rad/s of the calibrated one. */
static void start_filter(int enabled, float kp, float ki, float realign_deg)
{
    attitude_reset();
    attitude_state.enabled = (uint8_t)enabled;
    attitude_state.kp = kp;
    attitude_state.ki = ki;
    attitude_state.accel_gate_g = 0.15f;
    attitude_state.bias_limit = 0.1f;
    attitude_state.realign_deg = realign_deg;
}

static float integral_after(int enabled, int cycles)
{
    const float gyro[3] = {BIAS, -BIAS, 0.0f};
    const float acc[3] = {0.0f, 0.0f, 1.0f};
    float t[JOINT_COUNT];
    int i;
    start_filter(enabled, 1.0f, 0.2f, 0.0f); /* no realigning: the filter alone */
    balance_reset();
    balance_state.enabled = 1;
    balance_state.output_limit = 100.0f;
    balance_state.i_limit = 100.0f;
    balance_state.pid[BALANCE_ANKLE_ROLL].ki = 1.0f;
    for (i = 0; i < cycles; i++) {
        balance_input_t in;
        attitude_update(gyro, acc, 0.01f);
        in.roll_rate = attitude_state.rate[0];
        in.pitch_rate = attitude_state.rate[1];
        in.roll = attitude_state.roll;
        in.pitch = attitude_state.pitch;
        balance_process(SUPPORT_BOTH, &in, t);
    }
    return balance_state.pid[BALANCE_ANKLE_ROLL].i;
}

static void test_bias_is_learned(void **state)
{
    const float gyro[3] = {BIAS, -BIAS, 0.0f};
    const float acc[3] = {0.0f, 0.0f, 1.0f};
    int i;
    (void)state;
    start_filter(1, 1.0f, 0.2f, 0.0f);
    for (i = 0; i < 6000; i++) {
        attitude_update(gyro, acc, 0.01f);
    }
    assert_float_equal(attitude_state.bias[0], BIAS, 0.002);
    assert_float_equal(attitude_state.bias[1], -BIAS, 0.002);
    assert_float_equal(attitude_state.roll, 0.0f, 0.01);
}

static void test_benefit_for_the_i_term(void **state)
{
    float without = integral_after(0, 6000);
    float with = integral_after(1, 6000);
    (void)state;
    printf("I term after 60 s with a 0.05 rad/s gyro bias: %.4f rad without, %.4f rad with "
           "drift compensation\n", (double)without, (double)with);
    assert_float_equal(without, -3.0f, 0.02);   /* -bias * 60 s */
    /* With it, the integral is minus the fused tilt's change, which the accelerometers hold
     * near 0 (measured: 0.0000 rad); without, every second adds the bias. */
    assert_true(fabsf(with) < 0.01f);
    assert_true(fabsf(with) < 0.01f * fabsf(without));
}

static void test_tilt_and_gate(void **state)
{
    const float gyro[3] = {0.0f, 0.0f, 0.0f};
    const float tilted[3] = {-0.5f, 0.0f, 0.866f}; /* pitched 30 degrees */
    const float jolt[3] = {0.0f, 0.0f, 1.6f};
    int i;
    (void)state;
    start_filter(1, 2.0f, 0.0f, 0.0f); /* the filter's own convergence here */
    for (i = 0; i < 500; i++) {
        attitude_update(gyro, tilted, 0.01f);
    }
    assert_float_equal(attitude_state.pitch, 0.5236f, 0.01);
    attitude_update(gyro, jolt, 0.01f);
    assert_int_equal(attitude_state.accel_trusted, 0);
}

static void test_calibration_averages(void **state)
{
    const float gyro[3] = {0.01f, 0.02f, -0.03f};
    const float acc[3] = {0.0f, 0.0f, 1.0f};
    const float nan3[3] = {NAN, 0.0f, 0.0f};
    int i;
    (void)state;
    attitude_reset();
    attitude_state.enabled = 0;
    assert_int_equal(attitude_calibrate(0), -1);
    assert_int_equal(attitude_calibrate(100), 0);
    for (i = 0; i < 100; i++) {
        attitude_update(gyro, acc, 0.01f);
    }
    assert_int_equal(attitude_state.calib_remaining, 0);
    assert_float_equal(attitude_state.calib_bias[2], -0.03f, 1e-6);
    attitude_update(gyro, acc, 0.01f);
    assert_float_equal(attitude_state.rate[1], 0.0f, 1e-6);
    attitude_update(nan3, acc, 0.01f);
    assert_true(isfinite(attitude_state.roll) && isfinite(attitude_state.rate[0]));
}

/* Set down upright after lying on the front: the estimate (90 degrees pitch) jumps to the
 * accelerometers after realign_ms of a still disagreement, and the bias learns nothing. */
static void test_realigns_when_put_down(void **state)
{
    const float gyro[3] = {0.0f, 0.0f, 0.0f};
    const float upright[3] = {0.0f, 0.0f, 1.0f};
    const float moving[3] = {0.3f, 0.3f, 0.0f};
    int i;
    (void)state;
    start_filter(1, 1.0f, 0.2f, 25.0f);
    attitude_state.realign_ms = 300.0f;
    attitude_state.realignments = 0;
    attitude_state.pitch = 1.5708f;
    for (i = 0; i < 29; i++) {
        attitude_update(gyro, upright, 0.01f);
    }
    assert_int_equal(attitude_state.realignments, 0);
    assert_true(attitude_state.pitch > 1.0f); /* only the slow pull so far */
    attitude_update(gyro, upright, 0.01f);
    assert_int_equal(attitude_state.realignments, 1);
    assert_float_equal(attitude_state.pitch, 0.0f, 0.005); /* and this cycle's update */
    /* While turning fast the same disagreement is the filter's business, not a jump. */
    attitude_state.pitch = 1.0f;
    for (i = 0; i < 100; i++) {
        attitude_update(moving, upright, 0.01f);
    }
    assert_int_equal(attitude_state.realignments, 1);
}

/* Tumbling: the estimate stays within one turn and the learned bias within its bound, however
 * far the accelerometers disagree along the way. */
static void test_tumbling_stays_bounded(void **state)
{
    const float spin[3] = {3.0f, -2.0f, 0.0f};
    const float side[3] = {0.0f, 1.0f, 0.05f}; /* 1 g, lying on the side: trusted */
    int i;
    (void)state;
    start_filter(1, 1.0f, 0.2f, 0.0f);
    for (i = 0; i < 500; i++) {
        attitude_update(spin, side, 0.01f);
        assert_true(fabsf(attitude_state.roll) <= 3.1416f && fabsf(attitude_state.pitch) <= 3.1416f);
        assert_true(fabsf(attitude_state.bias[0]) <= 0.1001f);
        assert_true(fabsf(attitude_state.bias[1]) <= 0.1001f);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bias_is_learned),
        cmocka_unit_test(test_benefit_for_the_i_term),
        cmocka_unit_test(test_tilt_and_gate),
        cmocka_unit_test(test_calibration_averages),
        cmocka_unit_test(test_realigns_when_put_down),
        cmocka_unit_test(test_tumbling_stays_bounded),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
