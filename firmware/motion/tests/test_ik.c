/*
 * Unit tests of the leg IK and FK: hand-computed cases (worked with the thesis's formulas on a
 * calculator, values in degrees below), FK(IK(p)) = p over a grid of reachable poses with the
 * sole kept flat, and unreachable or malformed targets clamped, flagged and never NaN.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "ik.h"

#define L 0.11f
#define DEG(x) ((x) * 0.0174532925f)

static void expect_leg(const ik_leg_t *a, float yaw, float roll, float hip, float knee,
                       float ankle, float aroll)
{
    const double tol = DEG(0.01);
    assert_float_equal(a->hip_yaw, DEG(yaw), tol);
    assert_float_equal(a->hip_roll, DEG(roll), tol);
    assert_float_equal(a->hip_pitch, DEG(hip), tol);
    assert_float_equal(a->knee_pitch, DEG(knee), tol);
    assert_float_equal(a->ankle_pitch, DEG(ankle), tol);
    assert_float_equal(a->ankle_roll, DEG(aroll), tol);
}

static void test_standing_pose_below_the_hip(void **state)
{
    /* d = 2 l cos 15 deg: beta = 15, alpha = 0 -> the simulated robot's standing pose. */
    ik_foot_t f = {0.0f, 0.0f, -2.0f * L * cosf(DEG(15.0f)), 0.0f};
    ik_leg_t a;
    (void)state;
    assert_int_equal(ik_leg(&f, L, &a), 0);
    expect_leg(&a, 0, 0, 15, -30, 15, 0);
}

static void test_foot_forward(void **state)
{
    /* alpha = atan(0.05/0.2) = 14.036, d = 0.20616, beta = acos(0.93709) = 20.435. */
    ik_foot_t f = {0.05f, 0.0f, -0.2f, 0.0f};
    ik_leg_t a;
    (void)state;
    assert_int_equal(ik_leg(&f, L, &a), 0);
    expect_leg(&a, 0, 0, 34.471f, -40.870f, 6.399f, 0);
}

static void test_foot_sideways(void **state)
{
    /* roll = atan(0.03/0.2) = 8.531, z3 = 0.20224, beta = acos(0.91927) = 23.182. */
    ik_foot_t f = {0.0f, 0.03f, -0.2f, 0.0f};
    ik_leg_t a;
    (void)state;
    assert_int_equal(ik_leg(&f, L, &a), 0);
    expect_leg(&a, 0, 8.531f, 23.182f, -46.363f, 23.182f, -8.531f);
}

static void test_foot_yawed(void **state)
{
    /* Yaw 30: x2 = 0.01732, y2 = -0.01, roll = -2.862, then the planar case. */
    ik_foot_t f = {0.02f, 0.0f, -0.2f, DEG(30.0f)};
    ik_leg_t a;
    (void)state;
    assert_int_equal(ik_leg(&f, L, &a), 0);
    expect_leg(&a, 30, -2.862f, 28.932f, -47.978f, 19.045f, 2.862f);
}

static void test_fk_of_ik_over_a_grid(void **state)
{
    int ix, iy, iz, iw, n = 0;
    (void)state;
    for (ix = -4; ix <= 4; ix++) {
        for (iy = -3; iy <= 3; iy++) {
            for (iz = 0; iz <= 5; iz++) {
                for (iw = -2; iw <= 2; iw++) {
                    ik_foot_t p = {0.015f * (float)ix, 0.015f * (float)iy,
                                   -0.15f - 0.01f * (float)iz, DEG(12.0f) * (float)iw};
                    ik_foot_t q;
                    ik_leg_t a;
                    assert_int_equal(ik_leg(&p, L, &a), 0);
                    ik_forward(&a, L, &q);
                    assert_float_equal(q.x, p.x, 1e-5);
                    assert_float_equal(q.y, p.y, 1e-5);
                    assert_float_equal(q.z, p.z, 1e-5);
                    assert_float_equal(q.yaw, p.yaw, 1e-6);
                    /* Sole flat: pitch chain sums to 0, ankle roll undoes hip roll. */
                    assert_float_equal(a.hip_pitch + a.knee_pitch + a.ankle_pitch, 0.0f, 1e-6);
                    assert_float_equal(a.hip_roll + a.ankle_roll, 0.0f, 1e-6);
                    n++;
                }
            }
        }
    }
    assert_int_equal(n, 9 * 7 * 6 * 5);
}

static int all_finite(const ik_leg_t *a)
{
    const float *v = &a->hip_yaw;
    int i;
    for (i = 0; i < 6; i++) {
        if (!isfinite(v[i])) {
            return 0;
        }
    }
    return 1;
}

static void test_too_far_is_clamped_straight(void **state)
{
    ik_foot_t f = {0.1f, 0.0f, -0.3f, 0.0f};
    ik_foot_t q;
    ik_leg_t a;
    (void)state;
    assert_true(ik_leg(&f, L, &a) & IK_CLAMPED_FAR);
    assert_true(all_finite(&a));
    assert_float_equal(a.knee_pitch, 0.0f, 1e-6);
    /* The clamped pose points the stretched leg at the target. */
    ik_forward(&a, L, &q);
    assert_float_equal(atan2f(q.x, -q.z), atan2f(f.x, -f.z), 1e-5);
    assert_float_equal(sqrtf(q.x * q.x + q.z * q.z), 2.0f * L, 1e-5);
}

static void test_too_near_and_too_wide_are_flagged(void **state)
{
    ik_foot_t near = {0.0f, 0.0f, -0.02f, 0.0f};
    ik_foot_t wide = {0.0f, 0.25f, -0.1f, 0.0f};
    ik_foot_t above = {0.0f, 0.0f, 0.1f, 2.0f};
    ik_leg_t a;
    (void)state;
    assert_true(ik_leg(&near, L, &a) & IK_CLAMPED_NEAR);
    assert_true(all_finite(&a));
    assert_float_equal(a.knee_pitch, -2.0f * IK_BETA_MAX, 1e-6);
    assert_true(ik_leg(&wide, L, &a) & IK_CLAMPED_ROLL);
    assert_true(all_finite(&a));
    assert_float_equal(a.hip_roll, IK_ROLL_MAX, 1e-6);
    assert_true(ik_leg(&above, L, &a) & (IK_CLAMPED_ROLL | IK_CLAMPED_NEAR | IK_CLAMPED_YAW));
    assert_true(all_finite(&a));
    assert_float_equal(a.hip_yaw, IK_YAW_MAX, 1e-6);
}

static void test_nan_and_infinity_are_rejected(void **state)
{
    ik_foot_t f = {NAN, 0.0f, -0.2f, 0.0f};
    ik_foot_t g = {0.0f, 0.0f, -INFINITY, 0.0f};
    ik_foot_t h = {0.0f, 0.0f, -0.2f, NAN};
    ik_leg_t a;
    (void)state;
    assert_int_equal(ik_leg(&f, L, &a), IK_BAD_INPUT);
    assert_true(all_finite(&a));
    assert_int_equal(ik_leg(&g, L, &a), IK_BAD_INPUT);
    assert_int_equal(ik_leg(&h, L, &a), IK_BAD_INPUT);
    assert_true(all_finite(&a));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_standing_pose_below_the_hip),
        cmocka_unit_test(test_foot_forward),
        cmocka_unit_test(test_foot_sideways),
        cmocka_unit_test(test_foot_yawed),
        cmocka_unit_test(test_fk_of_ik_over_a_grid),
        cmocka_unit_test(test_too_far_is_clamped_straight),
        cmocka_unit_test(test_too_near_and_too_wide_are_flagged),
        cmocka_unit_test(test_nan_and_infinity_are_rejected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
