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
#include "joints.h"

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
    head_reflex_state.use_attitude = 0;
    head_reflex_state.lead_ms = 0.0f;
    head_reflex_state.freefall_ms = 0.0f;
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

static const float upright[3] = {0.0f, 0.0f, 1.0f};

/* On the fused attitude: a tilt growing at 100 deg/s fires 150 ms of growth early. */
static void test_attitude_lead_fires_before_the_threshold(void **state)
{
    (void)state;
    head_reflex_state.use_attitude = 1;
    head_reflex_state.lead_ms = 150.0f;
    head_reflex_set_attitude(0.0f, 20.0f * 0.0174533f, 0.0f, 0.0f);
    head_reflex_process(upright, 1, t);
    assert_int_equal(head_reflex_state.active, 0); /* 20 degrees, still: no */
    assert_float_equal(head_reflex_state.tilt_deg, 20.0f, 1e-3);
    /* 30 degrees and falling at 100 deg/s: 30 + 15 > 40. */
    head_reflex_set_attitude(0.0f, 30.0f * 0.0174533f, 0.0f, 100.0f * 0.0174533f);
    head_reflex_process(upright, 2, t);
    assert_int_equal(head_reflex_state.active, 1);
    assert_float_equal(head_reflex_state.predicted_deg, 45.0f, 1e-2);
    assert_int_equal(head_reflex_state.fired_cycle, 2);
}

/* A tilt that is coming back (rate toward upright) is not extrapolated. */
static void test_attitude_recovering_tilt_does_not_fire(void **state)
{
    (void)state;
    head_reflex_state.use_attitude = 1;
    head_reflex_state.lead_ms = 150.0f;
    head_reflex_set_attitude(-35.0f * 0.0174533f, 0.0f, 3.0f, 0.0f);
    head_reflex_process(upright, 1, t);
    assert_int_equal(head_reflex_state.active, 0);
    assert_true(head_reflex_state.tilt_rate_deg_s < 0.0f);
    assert_float_equal(head_reflex_state.predicted_deg, 35.0f, 1e-2);
}

/* With use_attitude the jolting accelerometers of walking do not count as tilt, and a dip of
 * the acceleration shorter than freefall_ms does not count as free fall. */
static void test_attitude_ignores_jolts_and_short_dips(void **state)
{
    float jolt[3] = {0.9f, 0.0f, 0.6f}; /* 56 degrees from the accelerometers alone */
    float dip[3] = {0.0f, 0.0f, 0.2f};
    int i;
    (void)state;
    head_reflex_state.use_attitude = 1;
    head_reflex_state.lead_ms = 150.0f;
    head_reflex_state.freefall_ms = 60.0f;
    head_reflex_set_attitude(0.02f, 0.03f, 0.1f, 0.1f);
    for (i = 0; i < 10; i++) {
        head_reflex_process(jolt, (uint32_t)i, t);
    }
    for (i = 0; i < 5; i++) { /* 50 ms below 0.35 g */
        head_reflex_process(dip, (uint32_t)i, t);
    }
    head_reflex_process(upright, 20, t);
    assert_int_equal(head_reflex_state.triggers, 0);
    for (i = 0; i < 12; i++) { /* a real drop */
        head_reflex_process(dip, (uint32_t)(30 + i), t);
    }
    assert_int_equal(head_reflex_state.triggers, 1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_fires_and_holds_with_hysteresis, setup),
        cmocka_unit_test_setup(test_free_fall_fires, setup),
        cmocka_unit_test_setup(test_quiet_under_walking_sway, setup),
        cmocka_unit_test_setup(test_disabled_never_fires, setup),
        cmocka_unit_test_setup(test_attitude_lead_fires_before_the_threshold, setup),
        cmocka_unit_test_setup(test_attitude_recovering_tilt_does_not_fire, setup),
        cmocka_unit_test_setup(test_attitude_ignores_jolts_and_short_dips, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
