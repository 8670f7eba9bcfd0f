/*
 * Unit tests of the motion framework: the active module decides when another takes over, the
 * head path sets the head before the module, the reflex overrides everything last, and the
 * emergency stop latches until torque comes back.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "balance.h"
#include "fw_main.h"
#include "head_path.h"
#include "head_reflex.h"
#include "motion.h"
#include "param.h"
#include "motion_io.h"
#include "special_action.h"
#include "walk.h"

static int setup(void **state)
{
    (void)state;
    param_init();
    assert_int_equal(motion_register_params(), 0);
    motion_reset();
    fw_flags.estop = 0;
    fw_flags.torque_on = 1;
    return 0;
}

static void run(int n)
{
    int i;
    for (i = 0; i < n; i++) {
        motion_cycle();
    }
}

static void test_walk_hands_over_only_when_stable(void **state)
{
    int i, waited = 0;
    uint8_t last_walk_phase = WALK_WALKING;
    (void)state;
    run(110);
    assert_int_equal(motion_state.active, MOTION_STAND);
    walk_set_velocity(0.1f, 0.0f, 0.0f);
    assert_int_equal(motion_request(MOTION_WALK), 0);
    run(300);
    assert_int_equal(motion_state.active, MOTION_WALK);
    assert_int_equal(walk_state.phase, WALK_WALKING);
    assert_int_equal(fw_active_module, MOTION_WALK);
    sa_select(SA_CROUCH);
    assert_int_equal(motion_request(MOTION_SPECIAL), 0);
    assert_int_equal(motion_state.requested, MOTION_SPECIAL);
    for (i = 0; i < 1000 && motion_state.active == MOTION_WALK; i++) {
        last_walk_phase = walk_state.phase;
        motion_cycle();
        waited++;
    }
    assert_int_equal(motion_state.active, MOTION_SPECIAL);
    /* The switch came right after the walk had reached its standing stance, not before. */
    assert_int_equal(last_walk_phase, WALK_STANDING);
    assert_true(waited > 30); /* it finished its steps first */
    assert_int_equal(sa_state.playing, SA_CROUCH);
}

static void test_unknown_module_is_refused(void **state)
{
    (void)state;
    assert_int_equal(motion_request(MOTION_MODULE_COUNT), -1);
    assert_int_equal(motion_state.requested, MOTION_STAND);
}

static void test_head_path_runs_before_the_module_and_reflex_last(void **state)
{
    float pose[JOINT_COUNT];
    (void)state;
    assert_int_equal(head_path_start(HEAD_PATH_LOOK_AT, 300, -100, 200, motion_targets), 0);
    run(30);
    assert_float_equal(motion_out.joint_target[JOINT_HEAD_PAN], 30.0f * 0.0174533f, 1e-4);
    assert_float_equal(motion_out.joint_target[JOINT_HEAD_TILT], -10.0f * 0.0174533f, 1e-4);
    /* The Stand module leaves the head alone and holds the body. */
    motion_standing_pose(pose);
    assert_float_equal(motion_out.joint_target[JOINT_LEFT_KNEE_PITCH],
                       pose[JOINT_LEFT_KNEE_PITCH], 1e-5);
    /* Tilted 60 degrees: the reflex takes the head over in the same cycle. (Judged on the
     * accelerometers alone here: the attitude filter would need seconds to follow a tilt
     * that appears without any gyro rate.) */
    head_reflex_state.use_attitude = 0;
    motion_in.accel_g[0] = sinf(1.047f);
    motion_in.accel_g[2] = cosf(1.047f);
    run(5);
    assert_int_equal(head_reflex_state.active, 1);
    assert_float_equal(motion_out.joint_target[JOINT_HEAD_TILT],
                       head_reflex_state.safe_tilt_deg * 0.0174533f, 1e-4);
    /* ...while the head path's own target is untouched underneath. */
    assert_float_equal(motion_targets[JOINT_HEAD_TILT], -10.0f * 0.0174533f, 1e-4);
}

static void test_emergency_stop_latches(void **state)
{
    (void)state;
    run(10);
    motion_in.joint_present[JOINT_LEFT_KNEE_PITCH] = -0.9f;
    motion_emergency_stop();
    run(3);
    assert_int_equal(fw_flags.estop, 1);
    assert_int_equal(fw_flags.torque_on, 0);
    assert_int_equal(motion_state.active, MOTION_NONE);
    assert_int_equal(motion_request(MOTION_WALK), -1);
    /* The targets follow the measured pose, so torque-on does not jerk. */
    assert_float_equal(motion_out.joint_target[JOINT_LEFT_KNEE_PITCH], -0.9f, 1e-6);
    motion_set_torque(1);
    run(1);
    assert_int_equal(fw_flags.estop, 0);
    assert_int_equal(motion_state.active, MOTION_STAND);
    assert_float_equal(motion_out.joint_target[JOINT_LEFT_KNEE_PITCH], -0.9f, 0.02);
}

static void test_estop_flag_set_by_the_pc(void **state)
{
    (void)state;
    fw_flags.estop = 1; /* as a MASKED_WRITE would */
    run(1);
    assert_int_equal(motion_state.estop, 1);
    assert_int_equal(motion_state.active, MOTION_NONE);
}

/* motion_state and sa_state are globals the PC may write byte by byte; numbers that name no
 * module or action must run nothing rather than index past a table. */
static void test_module_numbers_written_by_the_pc_name_no_module(void **state)
{
    (void)state;
    run(10);
    motion_state.active = 200;
    motion_state.requested = 201;
    run(5);
    assert_int_equal(motion_state.active, MOTION_NONE);
    assert_int_equal(motion_state.requested, MOTION_NONE);
    assert_int_equal(fw_active_module, MOTION_NONE);
    /* A request afterwards still works. */
    assert_int_equal(motion_request(MOTION_STAND), 0);
    run(5);
    assert_int_equal(motion_state.active, MOTION_STAND);
    /* An action number out of range plays nothing, and the module hands back when asked. */
    sa_state.selected = 77;
    assert_int_equal(motion_request(MOTION_SPECIAL), 0);
    run(200);
    assert_int_equal(motion_state.active, MOTION_SPECIAL);
    assert_int_equal(sa_state.playing, SA_NONE);
    assert_int_equal(motion_request(MOTION_STAND), 0);
    run(200);
    assert_int_equal(motion_state.active, MOTION_STAND);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_walk_hands_over_only_when_stable, setup),
        cmocka_unit_test_setup(test_unknown_module_is_refused, setup),
        cmocka_unit_test_setup(test_head_path_runs_before_the_module_and_reflex_last, setup),
        cmocka_unit_test_setup(test_emergency_stop_latches, setup),
        cmocka_unit_test_setup(test_estop_flag_set_by_the_pc, setup),
        cmocka_unit_test_setup(test_module_numbers_written_by_the_pc_name_no_module, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
