/*
 * Unit tests of the head reflex: fires above the tilt threshold and in free fall, holds the
 * safe pose, releases only after the calm time below the lower threshold (hysteresis), stays
 * quiet under walking-like sway and jolts below the threshold.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "head_reflex.h"
#include "robot_joints.h"

static float t[JOINT_COUNT];

static int setup(void **state)
{
    (void)state;
    head_reflex_reset();
    head_reflex_state.enabled = 1;
    head_reflex_state.on_deg = 40.0f;
    head_reflex_state.off_deg = 20.0f;
    head_reflex_state.freefall_g = 0.35f;
    head_reflex_state.release_ms = 500;
    head_reflex_state.filter = 0.6f;
    head_reflex_state.safe_tilt_deg = 50.0f;
    head_reflex_state.triggers = 0;
    return 0;
}

static void tilt(float deg, int cycles)
{
    float a[3];
    int i;
    a[0] = sinf(deg * 0.0174533f);
    a[1] = 0.0f;
    a[2] = cosf(deg * 0.0174533f);
    for (i = 0; i < cycles; i++) {
        t[JOINT_HEAD_TILT] = 0.1f;
        head_reflex_process(a, (uint32_t)i, t);
    }
}

static void test_fires_and_holds_with_hysteresis(void **state)
{
    (void)state;
    tilt(35.0f, 100);
    assert_int_equal(head_reflex_state.active, 0);
    tilt(45.0f, 10);
    assert_int_equal(head_reflex_state.active, 1);
    assert_int_equal(head_reflex_state.triggers, 1);
    assert_float_equal(t[JOINT_HEAD_TILT], 50.0f * 0.0174533f, 1e-5);
    tilt(30.0f, 200); /* between the thresholds: stays active */
    assert_int_equal(head_reflex_state.active, 1);
    tilt(10.0f, 40); /* calm, but not yet 500 ms */
    assert_int_equal(head_reflex_state.active, 1);
    tilt(10.0f, 20);
    assert_int_equal(head_reflex_state.active, 0);
    assert_int_equal(head_reflex_state.triggers, 1);
    assert_float_equal(t[JOINT_HEAD_TILT], 0.1f, 0.0);
}

static void test_free_fall_fires(void **state)
{
    const float falling[3] = {0.0f, 0.05f, 0.2f};
    int i;
    (void)state;
    for (i = 0; i < 5; i++) {
        head_reflex_process(falling, 0, t);
    }
    assert_int_equal(head_reflex_state.active, 1);
}

static void test_quiet_under_walking_sway(void **state)
{
    int i;
    (void)state;
    for (i = 0; i < 6000; i++) {
        /* +-12 degrees of sway at 1.7 Hz plus 0.3 g vertical jolts at 3.3 Hz. */
        float sway = 12.0f * 0.0174533f * sinf(0.1068f * (float)i);
        float jolt = 1.0f + 0.3f * sinf(0.2136f * (float)i);
        float a[3];
        a[0] = 0.2f * sinf(0.3f * (float)i);
        a[1] = sinf(sway) * jolt;
        a[2] = cosf(sway) * jolt;
        head_reflex_process(a, (uint32_t)i, t);
    }
    assert_int_equal(head_reflex_state.triggers, 0);
}

static void test_disabled_never_fires(void **state)
{
    (void)state;
    head_reflex_state.enabled = 0;
    tilt(80.0f, 50);
    assert_int_equal(head_reflex_state.active, 0);
    assert_true(head_reflex_state.tilt_deg > 70.0f);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_fires_and_holds_with_hysteresis, setup),
        cmocka_unit_test_setup(test_free_fall_fires, setup),
        cmocka_unit_test_setup(test_quiet_under_walking_sway, setup),
        cmocka_unit_test_setup(test_disabled_never_fires, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
