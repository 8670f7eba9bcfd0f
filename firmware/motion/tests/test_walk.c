/*
 * Unit tests of the Walk module through the motion pipeline (balance and reflex quiet: the
 * robot "stands" still with 1 g straight up): gentle start, forward motion of the feet,
 * support-foot reporting, continuity (bounded joint accelerations) through start, zigzag
 * velocity changes and stop, the ZMP table against its formula, and parameter blending.
 *
 * Thresholds, for every joint target: acceleration (second difference / dt^2) below
 * 400 rad/s^2 (the default gait's knee peaks near 210-290 rad/s^2: a 25 mm lift in a 0.25 s
 * swing), and its change from one cycle to the next below 300 rad/s^2 (the lift's continuous
 * profile changes it by up to 150-250 per cycle at the start of a swing); a position step of
 * 0.015 rad or a speed step of 3 rad/s within one cycle would exceed it.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "balance.h"
#include "motion.h"
#include "param.h"
#include "motion_io.h"
#include "walk.h"

#define ACCEL_LIMIT 400.0f
#define ACCEL_STEP_LIMIT 300.0f

static float prev1[JOINT_COUNT];
static float prev2[JOINT_COUNT];
static int history;
static float worst_accel;
static float worst_accel_step;
static float prev_accel[JOINT_COUNT];

static int setup(void **state)
{
    (void)state;
    param_init();
    assert_int_equal(motion_register_params(), 0);
    motion_reset();
    balance_state.enabled = 0;
    history = 0;
    worst_accel = 0.0f;
    worst_accel_step = 0.0f;
    return 0;
}

static void cycle_checked(void)
{
    unsigned j;
    motion_cycle();
    for (j = 0; j < JOINT_COUNT; j++) {
        float t = motion_out.joint_target[j];
        assert_true(isfinite(t));
        if (history >= 2) {
            float a = (t - 2.0f * prev1[j] + prev2[j]) / (MOTION_DT_S * MOTION_DT_S);
            if (fabsf(a) > worst_accel) {
                worst_accel = fabsf(a);
            }
            if (history >= 3 && fabsf(a - prev_accel[j]) > worst_accel_step) {
                worst_accel_step = fabsf(a - prev_accel[j]);
            }
            prev_accel[j] = a;
        }
        prev2[j] = prev1[j];
        prev1[j] = t;
    }
    history++;
}

static void run(int cycles)
{
    int i;
    for (i = 0; i < cycles; i++) {
        cycle_checked();
    }
}

static void check_smooth(void)
{
    print_message("worst joint acceleration %.1f rad/s^2, worst change per cycle %.1f\n",
                  (double)worst_accel, (double)worst_accel_step);
    assert_true(worst_accel < ACCEL_LIMIT);
    assert_true(worst_accel_step < ACCEL_STEP_LIMIT);
}


static void start_walking(float vx, float vy, float vyaw)
{
    int deadline = 400;
    walk_set_velocity(vx, vy, vyaw);
    assert_int_equal(motion_request(MOTION_WALK), 0);
    /* Stand, then the walk's linear blend into its stance: judge the gait from its start. */
    while (!(motion_state.active == MOTION_WALK && walk_state.phase == WALK_STARTING)) {
        assert_true(--deadline > 0);
        motion_cycle();
    }
    history = 0;
}

static void test_ztable_matches_formula(void **state)
{
    float kt = sqrtf(9.81f / 0.25f) * 0.3f;
    unsigned i;
    (void)state;
    assert_float_equal(walk_state.table_kt, kt, 1e-4);
    for (i = 0; i < WALK_TABLE_SIZE; i++) {
        float tau = (float)i / (float)(WALK_TABLE_SIZE - 1u) - 0.5f;
        assert_float_equal(walk_zmp_table[i], 1.0f - coshf(kt * tau) / coshf(kt / 2.0f), 1e-5);
        assert_float_equal(walk_zmp_table[i], walk_zmp_table[WALK_TABLE_SIZE - 1u - i], 1e-6);
    }
    assert_float_equal(walk_zmp_table[0], 0.0f, 1e-7);
}

static void test_walks_forward_with_support_feet(void **state)
{
    int seen[4] = {0, 0, 0, 0};
    int i;
    uint32_t steps0;
    (void)state;
    start_walking(0.15f, 0.0f, 0.0f);
    assert_int_equal(motion_state.support, SUPPORT_BOTH);
    steps0 = walk_state.steps;
    for (i = 0; i < 600; i++) {
        float rx = walk_state.target[1].x;
        cycle_checked();
        seen[motion_state.support]++;
        assert_int_equal(walk_state.ik_flags[0] | walk_state.ik_flags[1], 0);
        if (motion_state.support == SUPPORT_RIGHT) {
            /* The right foot carries the robot: it moves back under the advancing body. */
            assert_true(walk_state.target[1].x <= rx + 1e-6f);
            assert_true(walk_state.foot[0].swinging);
            assert_true(walk_state.gait_phase < 0.5f);
        }
    }
    assert_int_equal(walk_state.phase, WALK_WALKING);
    assert_true(seen[SUPPORT_LEFT] > 50 && seen[SUPPORT_RIGHT] > 50 && seen[SUPPORT_BOTH] > 10);
    assert_int_equal(seen[SUPPORT_NONE], 0);
    assert_true(walk_state.steps - steps0 >= 19u); /* 6 s at 0.3 s per step */
    assert_true(walk_state.step_dx > 0.02f);
    check_smooth();
}

static void test_zigzag_and_stop_are_continuous(void **state)
{
    int k;
    (void)state;
    start_walking(0.1f, 0.0f, 0.0f);
    for (k = 0; k < 8; k++) {
        /* Direction changes every 2 s. */
        walk_set_velocity(0.1f, (k % 2) ? 0.08f : -0.08f, (k % 2) ? 0.3f : -0.3f);
        run(200);
        assert_int_equal(walk_state.ik_flags[0] | walk_state.ik_flags[1], 0);
    }
    walk_stop();
    run(400);
    assert_int_equal(walk_state.phase, WALK_STANDING);
    assert_int_equal(motion_state.support, SUPPORT_BOTH);
    assert_float_equal(walk_state.foot[0].x, 0.0f, 1e-3);
    assert_float_equal(walk_state.foot[1].yaw, 0.0f, 0.01);
    check_smooth();
}

static void test_direction_blends_the_parameter_sets(void **state)
{
    (void)state;
    walk_set_x.step_height = 20.0f;
    walk_set_y.step_height = 40.0f;
    start_walking(0.0f, 0.1f, 0.0f);
    run(600);
    assert_float_equal(walk_state.direction_y, 1.0f, 1e-6);
    assert_float_equal(walk_state.eff.step_height, 40.0f, 0.5);
    walk_set_velocity(0.1f, 0.1f, 0.0f);
    run(600);
    assert_float_equal(walk_state.eff.step_height, 30.0f, 0.5);
    check_smooth();
}

static void test_gentle_start_no_steps_before_sway(void **state)
{
    int i;
    (void)state;
    start_walking(0.3f, 0.0f, 0.0f);
    for (i = 0; i < 20; i++) {
        cycle_checked();
        if (walk_state.amplitude < 1.0f) {
            assert_float_equal(walk_state.step_dx, 0.0f, 1e-7);
        }
    }
    run(400);
    /* Full speed is clamped to stepLength. */
    assert_true(walk_state.step_dx <= walk_set_x.step_length * 0.001f + 1e-6f);
    check_smooth();
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_ztable_matches_formula, setup),
        cmocka_unit_test_setup(test_walks_forward_with_support_feet, setup),
        cmocka_unit_test_setup(test_zigzag_and_stop_are_continuous, setup),
        cmocka_unit_test_setup(test_direction_blends_the_parameter_sets, setup),
        cmocka_unit_test_setup(test_gentle_start_no_steps_before_sway, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
