/*
 * Unit tests of the motion command handler: each command's effect and reply, and malformed
 * requests answered with the documented error while nothing changes.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "attitude.h"
#include "fw_main.h"
#include "head_path.h"
#include "motion.h"
#include "param.h"
#include "motion_cmd.h"
#include "special_action.h"
#include "walk.h"

extern unsigned motion_test_gyro_calibrations;

static uint8_t reply[256];
static size_t reply_len;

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

static fw_status_t call(uint8_t cmd, const uint8_t *d, size_t n)
{
    return motion_cmd_handle(cmd, d, n, reply, sizeof reply, &reply_len);
}

static void test_walk_velocity_requests_walk(void **state)
{
    const uint8_t d[] = {0x96, 0x00, 0xCE, 0xFF, 0xF4, 0x01}; /* 150, -50 mm/s, 500 mrad/s */
    const uint8_t big[] = {0x40, 0x1F, 0, 0, 0, 0};           /* 8000 mm/s: clamped */
    (void)state;
    assert_int_equal(call(MOTION_CMD_WALK, d, 6), FW_OK);
    assert_int_equal(reply_len, 6);
    assert_memory_equal(reply, d, 6);
    assert_int_equal(motion_state.requested, MOTION_WALK);
    assert_float_equal(walk_state.cmd_vy, -0.05f, 1e-6);
    assert_int_equal(call(MOTION_CMD_WALK, big, 6), FW_OK);
    assert_int_equal(reply[0] | (reply[1] << 8), 1000);
    assert_int_equal(call(MOTION_CMD_WALK, d, 5), FW_E_BAD_LENGTH);
}

static void test_select_stop_and_state(void **state)
{
    const uint8_t walk = MOTION_WALK;
    const uint8_t bad = 9;
    (void)state;
    assert_int_equal(call(MOTION_CMD_SELECT, &bad, 1), FW_E_BAD_VALUE);
    assert_int_equal(motion_state.requested, MOTION_STAND);
    assert_int_equal(call(MOTION_CMD_SELECT, &walk, 1), FW_OK);
    assert_int_equal(reply_len, 2);
    assert_int_equal(reply[1], MOTION_WALK);
    assert_int_equal(call(MOTION_CMD_STOP, 0, 0), FW_OK);
    assert_int_equal(reply[1], MOTION_STAND);
    assert_int_equal(call(MOTION_CMD_STATE, 0, 0), FW_OK);
    assert_int_equal(reply_len, MOTION_STATE_REPLY_LEN);
    assert_int_equal(reply[0], MOTION_STAND);
    assert_int_equal(reply[4] & 0x02u, 0x02u); /* torque on */
    assert_int_equal(call(MOTION_CMD_STATE, &bad, 1), FW_E_BAD_LENGTH);
}

static void test_special_action_by_id_and_name(void **state)
{
    const uint8_t by_name[] = {0xFF, 'k', 'i', 'c', 'k', '_', 'r', 'i', 'g', 'h', 't'};
    const uint8_t unknown[] = {0xFF, 'f', 'l', 'y'};
    const uint8_t id = SA_CROUCH;
    const uint8_t bad = SA_COUNT;
    (void)state;
    assert_int_equal(call(MOTION_CMD_SPECIAL_ACTION, unknown, sizeof unknown), FW_E_BAD_VALUE);
    assert_int_equal(call(MOTION_CMD_SPECIAL_ACTION, &bad, 1), FW_E_BAD_VALUE);
    assert_int_equal(call(MOTION_CMD_SPECIAL_ACTION, by_name, sizeof by_name), FW_OK);
    assert_int_equal(reply[0], SA_KICK_RIGHT);
    assert_int_equal(motion_state.requested, MOTION_SPECIAL);
    assert_int_equal(call(MOTION_CMD_SPECIAL_INFO, &id, 1), FW_OK);
    assert_int_equal(reply[0], SA_COUNT);
    assert_int_equal(reply[3], 6);
    assert_memory_equal(&reply[4], "crouch", 6);
}

static void test_head_torque_calibration_estop(void **state)
{
    const uint8_t look[] = {HEAD_PATH_LOOK_AT, 0x2C, 0x01, 0x00, 0x00, 0xC8, 0x00};
    const uint8_t far[] = {HEAD_PATH_LOOK_AT, 0x10, 0x27, 0x00, 0x00, 0xC8, 0x00};
    const uint8_t off = 0, two = 2;
    const uint8_t cycles[] = {50, 0};
    (void)state;
    assert_int_equal(call(MOTION_CMD_HEAD_PATH, far, 7), FW_E_BAD_VALUE);
    assert_int_equal(head_path_state.path, HEAD_PATH_NONE);
    assert_int_equal(call(MOTION_CMD_HEAD_PATH, look, 7), FW_OK);
    assert_int_equal(head_path_state.path, HEAD_PATH_LOOK_AT);
    assert_int_equal(call(MOTION_CMD_TORQUE, &two, 1), FW_E_BAD_VALUE);
    assert_int_equal(call(MOTION_CMD_TORQUE, &off, 1), FW_OK);
    assert_int_equal(reply[0], 0);
    assert_int_equal(fw_flags.torque_on, 0);
    assert_int_equal(call(MOTION_CMD_CALIBRATE_GYRO, cycles, 2), FW_OK);
    assert_int_equal(motion_test_gyro_calibrations, 1);
    assert_int_equal(call(MOTION_CMD_CALIBRATE_GYRO, cycles, 2), FW_E_BUSY);
    assert_int_equal(attitude_state.calib_remaining, 50);
    assert_int_equal(call(MOTION_CMD_EMERGENCY_STOP, 0, 0), FW_OK);
    assert_int_equal(fw_flags.estop, 1);
    assert_int_equal(call(MOTION_CMD_WALK, (const uint8_t *)"\0\0\0\0\0\0", 6), FW_E_BUSY);
    assert_int_equal(call(0x4F, 0, 0), FW_E_UNKNOWN_COMMAND);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_walk_velocity_requests_walk, setup),
        cmocka_unit_test_setup(test_select_stop_and_state, setup),
        cmocka_unit_test_setup(test_special_action_by_id_and_name, setup),
        cmocka_unit_test_setup(test_head_torque_calibration_estop, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
