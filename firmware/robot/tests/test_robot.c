/*
 * test_robot.c - unit tests of the robot layer on the host platform's timed buses.
 *
 * A minimal platform: a test-owned microsecond clock, host_devices for the buses and ADC
 * registers, no storage. An emulated servo listener in this file answers READs of the present
 * position for the IDs the test chooses, so present-angle read-back, the SYNC_WRITE of goals,
 * torque switching, a missing servo and the silent bus of the POSIX program are all exercised
 * through the real bus master and the real byte timing.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "dxl_packet.h"
#include "fw_main.h"
#include "host_devices.h"
#include "param.h"
#include "robot.h"

static uint32_t now_us;

static uint32_t t_time_us(void) { return now_us; }
static uint32_t t_clock_ns(void) { return now_us * 1000u; }
static size_t t_pc_read(uint8_t *b, size_t m) { (void)b; (void)m; return 0; }
static size_t t_pc_write(const uint8_t *b, size_t n) { (void)b; return n; }
static size_t t_pc_tx_space(void) { return 4096; }
static int t_storage_read(uint32_t o, uint8_t *b, size_t l) { (void)o; (void)b; (void)l; return -1; }
static int t_storage_write(uint32_t o, const uint8_t *b, size_t l) { (void)o; (void)b; (void)l; return -1; }
static void t_lock(void) {}
static size_t t_build_id(uint8_t *o, size_t m) { (void)o; (void)m; return 0; }
static size_t t_regions(fw_mem_region_t *o, size_t m) { (void)o; (void)m; return 0; }

static const fw_platform_t platform = {
    t_time_us,      t_clock_ns,      t_pc_read, t_pc_write, t_pc_tx_space,
    t_storage_read, t_storage_write, t_lock,    t_lock,     t_build_id,
    t_regions,      0,
};

/* --- an emulated bus: records what the master sent, answers READs of chosen servos ------- */

#define MAX_SEEN 4096u
static uint8_t seen[HOST_BUS_COUNT][MAX_SEEN];
static size_t seen_len[HOST_BUS_COUNT];
static uint8_t answering[256];           /* IDs that answer */
static uint16_t servo_position[256];     /* what they report */
static uint16_t servo_load[256];         /* raw: bit 10 the direction */
static unsigned reads_answered;

static void listener(void *ctx, unsigned bus, const uint8_t *data, size_t n, uint32_t end_us)
{
    (void)ctx;
    if (seen_len[bus] + n <= MAX_SEEN) {
        memcpy(&seen[bus][seen_len[bus]], data, n);
        seen_len[bus] += n;
    }
    if (n == 8u && data[4] == DXL_INST_READ && answering[data[2]]) {
        uint8_t params[6] = {0};
        uint8_t reply[DXL_MAX_PACKET];
        size_t len;
        dxl_put_u16(params, servo_position[data[2]]);
        dxl_put_u16(&params[4], servo_load[data[2]]);
        len = dxl_build(reply, sizeof reply, data[2], 0u, params, data[6]);
        /* 20 us return delay, as a tuned servo would have. */
        assert_int_equal(host_bus_deliver(bus, reply, len, end_us + 20u), 0);
        reads_answered++;
    }
}

/* Time moves in 10 us steps; the servo buses are served every step, cycles every 10 ms. */
static void run_cycles(unsigned cycles)
{
    unsigned c, t;
    for (c = 0; c < cycles; c++) {
        robot_sensors_cycle();
        robot_servo_output_cycle();
        for (t = 0; t < 1000u; t++) {
            now_us += 10u;
            (void)host_bus_service();
            robot_bus_poll();
        }
    }
}

static int setup(void **state)
{
    (void)state;
    now_us = 1000u;
    memset(seen_len, 0, sizeof seen_len);
    memset(answering, 0, sizeof answering);
    memset(servo_position, 0, sizeof servo_position);
    memset(servo_load, 0, sizeof servo_load);
    reads_answered = 0;
    host_devices_init(t_time_us);
    host_bus_set_listener(listener, NULL);
    assert_int_equal(fw_init(&platform, &host_device_hooks), 0);
    robot_init();
    return 0;
}

/* Find the SYNC_WRITE of goal positions in what bus b carried; returns its start or -1. */
static long find_sync_write(unsigned b)
{
    size_t i;
    for (i = 0; i + 7u < seen_len[b]; i++) {
        if (seen[b][i] == 0xFFu && seen[b][i + 1u] == 0xFFu && seen[b][i + 2u] == DXL_ID_BROADCAST &&
            seen[b][i + 4u] == DXL_INST_SYNC_WRITE && seen[b][i + 5u] == DXL_ADDR_GOAL_POSITION) {
            return (long)i;
        }
    }
    return -1;
}

static uint16_t goal_in_sync_write(unsigned b, long at, uint8_t id)
{
    const uint8_t *p = &seen[b][at];
    size_t count = (size_t)(p[3] - 4u) / 3u, k;
    for (k = 0; k < count; k++) {
        if (p[7u + 3u * k] == id) {
            return dxl_get_u16(&p[8u + 3u * k]);
        }
    }
    fail_msg("servo %u not in the SYNC_WRITE", id);
    return 0;
}

static void test_joint_parameters_registered_with_the_wiring(void **state)
{
    uint16_t id = param_find("joint.right_hip_roll.id");
    const param_def_t *d;
    (void)state;
    assert_int_not_equal(id, PARAM_NO_ID);
    d = param_def(id);
    assert_int_equal(d->def.u, 12u);
    assert_int_equal(robot_joints[JOINT_RIGHT_HIP_ROLL].servo_id, 12u);
    assert_int_equal(robot_joints[JOINT_RIGHT_HIP_ROLL].bus, 1u);
    assert_int_equal(robot_joints[JOINT_RIGHT_HIP_ROLL].reversed, 1u);
    assert_int_equal(robot_joints[JOINT_LEFT_HIP_ROLL].reversed, 0u);
    assert_true(param_find("joint.waist_yaw.max_deg") != PARAM_NO_ID);
    assert_true(param_find("joint.head_pan.offset") != PARAM_NO_ID);
}

static void test_angle_unit_conversion_honours_direction_offset_and_limits(void **state)
{
    const float unit = 300.0f / 1024.0f * 3.14159265f / 180.0f;
    (void)state;
    assert_int_equal(robot_rad_to_units(JOINT_LEFT_HIP_ROLL, 0.0f), 512u);
    assert_int_equal(robot_rad_to_units(JOINT_LEFT_HIP_ROLL, 10.0f * unit), 522u);
    assert_int_equal(robot_rad_to_units(JOINT_RIGHT_HIP_ROLL, 10.0f * unit), 502u);
    robot_joints[JOINT_LEFT_HIP_ROLL].offset_units = -7;
    assert_int_equal(robot_rad_to_units(JOINT_LEFT_HIP_ROLL, 10.0f * unit), 515u);
    assert_float_equal(robot_units_to_rad(JOINT_LEFT_HIP_ROLL, 515u), 10.0f * unit, 1e-5f);
    assert_float_equal(robot_units_to_rad(JOINT_RIGHT_HIP_ROLL, 502u), 10.0f * unit, 1e-5f);
    /* Limits: the knee cannot be commanded straighter than 0 or past -150 degrees. */
    assert_int_equal(robot_rad_to_units(JOINT_LEFT_KNEE_PITCH, 1.0f), 512u);
    assert_int_equal(robot_rad_to_units(JOINT_LEFT_KNEE_PITCH, -10.0f),
                     robot_rad_to_units(JOINT_LEFT_KNEE_PITCH, -150.0f * 3.14159265f / 180.0f));
    /* A NaN target parks the joint at its lower limit instead of sending garbage. */
    assert_int_equal(robot_rad_to_units(JOINT_LEFT_HIP_YAW, NAN),
                     robot_rad_to_units(JOINT_LEFT_HIP_YAW, -45.0f * 3.14159265f / 180.0f));
}

static void test_targets_start_at_the_standing_pose(void **state)
{
    (void)state;
    assert_float_equal(robot_joint_target[JOINT_LEFT_KNEE_PITCH], -30.0f * 3.14159265f / 180.0f,
                       1e-5f);
    assert_float_equal(robot_joint_target[JOINT_RIGHT_HIP_PITCH], 15.0f * 3.14159265f / 180.0f,
                       1e-5f);
    robot_joint_target[JOINT_LEFT_KNEE_PITCH] = 0.0f;
    robot_hold();
    assert_float_equal(robot_joint_target[JOINT_LEFT_KNEE_PITCH], -30.0f * 3.14159265f / 180.0f,
                       1e-5f);
}

static void test_goals_go_out_as_one_sync_write_per_bus(void **state)
{
    long at0, at1;
    (void)state;
    robot_joint_target[JOINT_HEAD_PAN] = 0.5f;
    robot_joint_target[JOINT_WAIST_YAW] = -0.25f;
    run_cycles(1);
    at0 = find_sync_write(0);
    at1 = find_sync_write(1);
    assert_true(at0 >= 0 && at1 >= 0);
    assert_int_equal(seen[0][at0 + 3], 4u + 3u * 10u); /* 10 servos on bus 0 */
    assert_int_equal(seen[1][at1 + 3], 4u + 3u * 11u); /* 11 on bus 1 */
    assert_int_equal(goal_in_sync_write(0, at0, 10u), robot_rad_to_units(JOINT_HEAD_PAN, 0.5f));
    assert_int_equal(goal_in_sync_write(1, at1, 21u),
                     robot_rad_to_units(JOINT_WAIST_YAW, -0.25f));
}

/* The torque-enable WRITEs (broadcast, address 24) bus b carried, in order, into out. */
static size_t torque_writes(unsigned b, uint8_t *out, size_t max)
{
    size_t i, n = 0;
    for (i = 0; i + 7u < seen_len[b] && n < max; i++) {
        const uint8_t *p = &seen[b][i];
        if (p[0] == 0xFFu && p[1] == 0xFFu && p[2] == DXL_ID_BROADCAST && p[3] == 4u &&
            p[4] == DXL_INST_WRITE && p[5] == DXL_ADDR_TORQUE_ENABLE) {
            out[n++] = p[6];
        }
    }
    return n;
}

static void test_a_manual_target_overrides_one_joint(void **state)
{
    long at;
    (void)state;
    robot_joint_target[JOINT_HEAD_TILT] = 0.1f;
    robot_manual_target[JOINT_HEAD_TILT] = -0.3f;
    robot_manual_target[JOINT_WAIST_YAW] = 0.4f; /* its bit is not set: ignored */
    robot_manual_mask = 1u << JOINT_HEAD_TILT;
    run_cycles(1);
    at = find_sync_write(1);
    assert_true(at >= 0);
    assert_int_equal(goal_in_sync_write(1, at, 20u), robot_rad_to_units(JOINT_HEAD_TILT, -0.3f));
    assert_int_equal(goal_in_sync_write(1, at, 21u),
                     robot_rad_to_units(JOINT_WAIST_YAW, robot_joint_target[JOINT_WAIST_YAW]));
}

static void test_torque_follows_the_flags_and_estop_wins(void **state)
{
    uint8_t writes[16];
    size_t n;
    (void)state;
    run_cycles(1); /* robot.torque_at_start switches it on */
    assert_int_equal(fw_flags.torque_on, 1);
    assert_int_equal(robot_torque_enabled, 1);
    fw_flags.estop = 1;
    run_cycles(1);
    assert_int_equal(robot_torque_enabled, 0);
    fw_flags.estop = 0;
    fw_flags.torque_on = 0;
    run_cycles(1);
    assert_int_equal(robot_torque_enabled, 0);
    fw_flags.torque_on = 1;
    run_cycles(2);
    n = torque_writes(1, writes, sizeof writes);
    /* on at start, off by estop, (no change: not resent), on again, then nothing new */
    assert_int_equal(n, 3u);
    assert_int_equal(writes[0], 1u);
    assert_int_equal(writes[1], 0u);
    assert_int_equal(writes[2], 1u);
}

static void test_present_angles_from_status_queries_and_a_missing_servo(void **state)
{
    unsigned id;
    const dxl_servo_t *missing;
    (void)state;
    for (id = 1; id <= 21u; id++) {
        answering[id] = 1;
        servo_position[id] = 512u;
    }
    answering[4] = 0;                  /* left knee: unplugged */
    servo_position[10] = 512u + 100u;  /* head pan turned */
    servo_position[12] = 512u + 50u;   /* right hip roll, mirrored */
    servo_load[6] = 0x400u | 256u;     /* left ankle roll: a quarter of its torque, negative */
    servo_load[12] = 512u;             /* right hip roll: half, positive, mirrored */
    run_cycles(20);
    assert_true(reads_answered > 100u);
    assert_true(robot_present_valid[JOINT_HEAD_PAN]);
    assert_float_equal(robot_joint_present[JOINT_HEAD_PAN], robot_units_to_rad(JOINT_HEAD_PAN, 612u),
                       1e-6f);
    assert_true(robot_joint_present[JOINT_RIGHT_HIP_ROLL] < 0.0f);
    /* Loads as signed fractions of the servo's torque, in the joint's sign. */
    assert_float_equal(robot_joint_load[JOINT_LEFT_ANKLE_ROLL], -256.0f / 1023.0f, 1e-6f);
    assert_float_equal(robot_joint_load[JOINT_RIGHT_HIP_ROLL], -512.0f / 1023.0f, 1e-6f);
    assert_float_equal(robot_joint_load[JOINT_HEAD_PAN], 0.0f, 1e-9f);
    assert_false(robot_present_valid[JOINT_LEFT_KNEE_PITCH]);
    missing = dxl_bus_servo(&robot_buses[0], 4u);
    assert_non_null(missing);
    assert_true(missing->timeouts > 0u);
    /* The bus kept going: every other servo on bus 0 answered too, and in the last cycle
     * many queries fit besides the timeouts. */
    assert_true(dxl_bus_servo(&robot_buses[0], 5u)->replies > 0u);
    assert_true(robot_bus_stats.status_queries >= 10u);
    assert_true(robot_bus_stats.timeouts >= 1u);
}

static void test_silent_buses_stay_healthy(void **state)
{
    (void)state;
    host_bus_set_listener(NULL, NULL); /* the POSIX program: nobody on the bus */
    run_cycles(50);
    assert_true(robot_buses[0].total.timeouts > 50u);
    assert_true(robot_buses[1].total.timeouts > 50u);
    /* Goals still went out every cycle: the control ring is never starved by the timeouts. */
    assert_int_equal(robot_buses[0].total.queue_full, 0u);
    assert_true(robot_buses[0].total.control_sent >= 50u);
    assert_true(robot_bus_stats.control_packets >= 1u);
}

static void feed_adc(const uint16_t *counts, unsigned samples)
{
    unsigned s, c;
    for (s = 0; s < samples; s++) {
        for (c = 0; c < ROBOT_ADC_CHANNELS; c++) {
            host_adc_set(c, counts[c]);
        }
        robot_adc_sample();
    }
}

static void test_gyro_bias_is_calibrated_and_rates_are_scaled(void **state)
{
    /* Still robot: gyros at their (biased) zero-rate levels, accel z at +1 g. */
    uint16_t still[6] = {515, 508, 512, 512, 512, 605};
    uint16_t turning[6] = {515 + 89, 508, 512, 512, 512, 605};
    unsigned c;
    (void)state;
    assert_int_equal(fw_flags.calibrating, 1); /* starts calibrating */
    for (c = 0; c < 60u; c++) {
        feed_adc(still, 40);
        robot_sensors_cycle();
    }
    assert_int_equal(fw_flags.calibrating, 0);
    assert_float_equal(robot_gyro_bias_counts[0], 515.0f, 0.5f);
    assert_float_equal(robot_gyro_bias_counts[1], 508.0f, 0.5f);
    assert_float_equal(robot_gyro_rad_s[0], 0.0f, 0.02f);
    assert_float_equal(robot_accel_g[2], 1.0f, 0.02f);
    assert_true(robot_adc_samples == 60u * 40u);
    feed_adc(turning, 400);
    robot_sensors_cycle();
    assert_float_equal(robot_gyro_rad_s[0], 1.0f, 0.02f); /* 89 counts per rad/s */
    /* The filter smooths at the ADC rate: one sample of a step moves it only part way. */
    feed_adc(still, 1);
    assert_true(robot_adc_filtered[0] > 515u + 70u);
    assert_int_equal(robot_adc_raw[0], 515u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_joint_parameters_registered_with_the_wiring, setup),
        cmocka_unit_test_setup(test_angle_unit_conversion_honours_direction_offset_and_limits,
                               setup),
        cmocka_unit_test_setup(test_targets_start_at_the_standing_pose, setup),
        cmocka_unit_test_setup(test_goals_go_out_as_one_sync_write_per_bus, setup),
        cmocka_unit_test_setup(test_a_manual_target_overrides_one_joint, setup),
        cmocka_unit_test_setup(test_torque_follows_the_flags_and_estop_wins, setup),
        cmocka_unit_test_setup(test_present_angles_from_status_queries_and_a_missing_servo, setup),
        cmocka_unit_test_setup(test_silent_buses_stay_healthy, setup),
        cmocka_unit_test_setup(test_gyro_bias_is_calibrated_and_rates_are_scaled, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
