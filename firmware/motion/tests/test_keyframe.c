/*
 * Unit tests of the keyframe engine, the built-in special actions and the head paths:
 * linear interpolation over the dwell time, the abort successor, consistency of every
 * built-in action, look-up by name, and the scan path looping.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "head_path.h"
#include "keyframe.h"
#include "special_action.h"

static const uint8_t joints[] = {JOINT_LEFT_KNEE_PITCH, JOINT_WAIST_YAW};
static const int16_t a0[] = {-100, 200};
static const int16_t a1[] = {-300, 0};
static const int16_t a2[] = {0, 0};
static const kf_state_t states[] = {
    {a0, 100, 1, 2, SUPPORT_BOTH},
    {a1, 50, KF_END, KF_END, SUPPORT_LEFT},
    {a2, 20, KF_END, KF_END, SUPPORT_BOTH},
};
static const kf_action_t action = {"test", 2, joints, 3, states};
static kf_player_t player;

static void test_linear_interpolation_then_next(void **state)
{
    float t[JOINT_COUNT] = {0};
    (void)state;
    kf_start(&player, &action, t);
    assert_int_equal(player.running, 1);
    assert_int_equal(kf_step(&player, 50, t), 1);
    /* Halfway from 0 to -10 degrees and 0 to 20 degrees. */
    assert_float_equal(t[JOINT_LEFT_KNEE_PITCH], -5.0f * 0.0174533f, 1e-5);
    assert_float_equal(t[JOINT_WAIST_YAW], 10.0f * 0.0174533f, 1e-5);
    assert_float_equal(t[JOINT_HEAD_PAN], 0.0f, 0.0);
    (void)kf_step(&player, 50, t);
    assert_int_equal(player.state, 1);
    assert_int_equal(player.support, SUPPORT_LEFT);
    (void)kf_step(&player, 30, t);
    assert_float_equal(t[JOINT_LEFT_KNEE_PITCH], -22.0f * 0.0174533f, 1e-5);
    assert_int_equal(kf_step(&player, 30, t), 0);
    assert_float_equal(t[JOINT_LEFT_KNEE_PITCH], -30.0f * 0.0174533f, 1e-5);
}

static void test_abort_takes_the_other_successor(void **state)
{
    float t[JOINT_COUNT] = {0};
    (void)state;
    kf_start(&player, &action, t);
    kf_abort(&player);
    (void)kf_step(&player, 100, t);
    assert_int_equal(player.state, 2);
}

static void test_builtin_actions_are_consistent_and_end(void **state)
{
    uint8_t id;
    (void)state;
    for (id = 0; id < SA_COUNT; id++) {
        const kf_action_t *a = sa_action(id);
        float t[JOINT_COUNT] = {0};
        int cycles = 0;
        assert_non_null(a);
        assert_int_equal(kf_check(a), 0);
        assert_int_equal(sa_find(a->name, (uint8_t)strlen(a->name)), id);
        kf_start(&player, a, t);
        while (kf_step(&player, 10, t) && cycles < 2000) {
            cycles++;
        }
        assert_true(cycles < 2000);
        /* Every action but the crouch ends standing: knees at -30 degrees. */
        if (id != SA_CROUCH) {
            assert_float_equal(t[JOINT_LEFT_KNEE_PITCH], -30.0f * 0.0174533f, 1e-4);
        }
    }
    assert_null(sa_action(SA_COUNT));
    assert_int_equal(sa_find("dance", 5), SA_NONE);
}

static void test_kick_aborted_puts_the_foot_down(void **state)
{
    float t[JOINT_COUNT] = {0};
    int cycles = 0;
    (void)state;
    kf_start(&player, sa_action(SA_KICK_LEFT), t);
    while (player.state < 1) {
        (void)kf_step(&player, 10, t);
    }
    kf_abort(&player);
    while (kf_step(&player, 10, t)) {
        /* The kick itself (state 3) never comes. */
        assert_int_not_equal(player.state, 3);
        cycles++;
    }
    assert_true(cycles > 0);
}

static void test_scan_loops_and_look_at_holds(void **state)
{
    float t[JOINT_COUNT] = {0};
    int i;
    uint32_t entered;
    (void)state;
    head_path_reset();
    assert_int_equal(head_path_start(HEAD_PATH_SCAN, 0, 0, 0, t), 0);
    for (i = 0; i < 1000; i++) {
        head_path_process(t);
    }
    entered = head_path_state.player.states_entered;
    assert_true(entered > 8u); /* more than two rounds of four states in 10 s */
    assert_true(head_path_state.player.running);
    assert_int_equal(head_path_start(HEAD_PATH_LOOK_AT, 2000, 0, 100, t), -1);
    assert_int_equal(head_path_start(HEAD_PATH_COUNT, 0, 0, 100, t), -1);
    assert_int_equal(head_path_state.path, HEAD_PATH_SCAN);
    assert_int_equal(head_path_start(HEAD_PATH_LOOK_AT, -450, 200, 100, t), 0);
    for (i = 0; i < 50; i++) {
        head_path_process(t);
    }
    assert_float_equal(t[JOINT_HEAD_PAN], -45.0f * 0.0174533f, 1e-5);
    assert_float_equal(t[JOINT_HEAD_TILT], 20.0f * 0.0174533f, 1e-5);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linear_interpolation_then_next),
        cmocka_unit_test(test_abort_takes_the_other_successor),
        cmocka_unit_test(test_builtin_actions_are_consistent_and_end),
        cmocka_unit_test(test_kick_aborted_puts_the_foot_down),
        cmocka_unit_test(test_scan_loops_and_look_at_holds),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
