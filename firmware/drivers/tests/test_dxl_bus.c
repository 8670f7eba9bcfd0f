/*
 * Unit tests of the Dynamixel bus master against a timed bus double (tests/sim_port.c):
 * control-before-query priority, reply timeouts and a missing servo, corrupted and late
 * replies, ring-buffer wrap-around, partial UART writes, clock wrap-around, and how many
 * status queries fit in a 10 ms cycle at 1 Mbaud.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "dxl_bus.h"
#include "sim_port.h"

static sim_port_t g_sim;
static dxl_bus_t g_bus;

/* The k-th packet the master put on the wire: its start in the log, or -1. */
static int packet_at(const sim_port_t *sim, size_t k, size_t *len_out)
{
    size_t at = 0u;
    size_t i = 0u;
    while (at + 4u <= sim->log_len) {
        size_t len = (size_t)sim->log[at + 3u] + 4u;
        if (i == k) {
            *len_out = len;
            return (int)at;
        }
        at += len;
        ++i;
    }
    return -1;
}

static size_t packets_sent(const sim_port_t *sim)
{
    size_t len;
    size_t k = 0u;
    while (packet_at(sim, k, &len) >= 0) {
        ++k;
    }
    return k;
}

static uint8_t packet_instruction(const sim_port_t *sim, size_t k)
{
    size_t len;
    int at = packet_at(sim, k, &len);
    assert_true(at >= 0);
    return sim->log[at + 4];
}

static uint8_t packet_id(const sim_port_t *sim, size_t k)
{
    size_t len;
    int at = packet_at(sim, k, &len);
    assert_true(at >= 0);
    return sim->log[at + 2];
}

static void setup_bus(uint32_t start_us, uint16_t return_delay_us, int servos, int missing_id)
{
    dxl_port_t port;
    int i;
    sim_init(&g_sim, start_us);
    for (i = 1; i <= servos; ++i) {
        sim_servo_t *s = sim_add_servo(&g_sim, (uint8_t)i, return_delay_us);
        if (i == missing_id) {
            s->present = 0u;
        }
    }
    port = sim_port(&g_sim);
    dxl_bus_init(&g_bus, &port, NULL);
    for (i = 1; i <= servos; ++i) {
        assert_true(dxl_bus_add_servo(&g_bus, (uint8_t)i) >= 0);
    }
}

static void test_add_servo_rejects_duplicates_and_bad_ids(void **state)
{
    (void)state;
    setup_bus(0u, 0u, 2, 0);
    assert_int_equal(dxl_bus_add_servo(&g_bus, 1), -1);
    assert_int_equal(dxl_bus_add_servo(&g_bus, DXL_ID_BROADCAST), -1);
    assert_null(dxl_bus_servo(&g_bus, 9));
    assert_non_null(dxl_bus_servo(&g_bus, 2));
}

static void test_queue_rejects_malformed_packets(void **state)
{
    dxl_packet_t pkt;
    size_t n;
    (void)state;
    setup_bus(0u, 0u, 1, 0);
    n = dxl_build_ping(pkt.bytes, sizeof pkt.bytes, 1);
    pkt.len = (uint8_t)n;
    pkt.bytes[n - 1u] ^= 0xFFu;
    assert_false(dxl_queue_control(&g_bus, &pkt));
    pkt.len = 3u;
    assert_false(dxl_queue_query(&g_bus, &pkt));
    assert_false(dxl_queue_query(&g_bus, NULL));
    assert_true(dxl_bus_idle(&g_bus));
}

static void test_control_goes_before_queries(void **state)
{
    const uint8_t goal[2] = {0x00, 0x02};
    (void)state;
    setup_bus(0u, 0u, 3, 0);
    assert_true(dxl_query_read(&g_bus, 1, DXL_ADDR_PRESENT_POSITION, 2));
    assert_true(dxl_query_read(&g_bus, 2, DXL_ADDR_PRESENT_POSITION, 2));
    assert_true(dxl_query_read(&g_bus, 3, DXL_ADDR_PRESENT_POSITION, 2));
    assert_true(dxl_control_write(&g_bus, 3, DXL_ADDR_GOAL_POSITION, goal, 2));

    /* Queued last, sent first. */
    sim_run(&g_sim, &g_bus, 200u, 1u);
    assert_int_equal(packet_instruction(&g_sim, 0), DXL_INST_WRITE);
    assert_int_equal(packet_instruction(&g_sim, 1), DXL_INST_READ);
    assert_int_equal(packet_id(&g_sim, 1), 1);
    /* The first query is on the bus; a control packet queued now overtakes the other two. */
    assert_int_equal(g_bus.state, DXL_STATE_RX);
    assert_true(dxl_control_write(&g_bus, 2, DXL_ADDR_GOAL_POSITION, goal, 2));
    sim_run(&g_sim, &g_bus, 2000u, 1u);
    assert_int_equal(packets_sent(&g_sim), 5);
    assert_int_equal(packet_instruction(&g_sim, 2), DXL_INST_WRITE);
    assert_int_equal(packet_id(&g_sim, 2), 2);
    assert_int_equal(packet_id(&g_sim, 3), 2);
    assert_int_equal(packet_id(&g_sim, 4), 3);
    assert_int_equal(g_bus.total.queries_answered, 3);
    assert_int_equal(g_bus.total.timeouts, 0);
    assert_int_equal(dxl_get_u16(&g_sim.servos[2].table[DXL_ADDR_GOAL_POSITION]), 0x200);
    assert_true(dxl_bus_idle(&g_bus));
}

static void test_missing_servo_times_out_and_bus_moves_on(void **state)
{
    dxl_servo_t *missing;
    size_t k;
    size_t n;
    uint32_t worst_gap = 0u;
    /* Query 8 bytes out, reply 12 bytes, plus the configured allowance. */
    const uint32_t timeout_budget = 80u + 12u * 10u + dxl_default_config().reply_timeout_us;
    (void)state;
    setup_bus(0u, 0u, 3, 2);
    dxl_bus_set_autopoll(&g_bus, DXL_ADDR_PRESENT_POSITION, 6);
    sim_run(&g_sim, &g_bus, 10000u, 1u);

    missing = dxl_bus_servo(&g_bus, 2);
    assert_int_equal(missing->seen, 0);
    assert_int_equal(missing->replies, 0);
    assert_true(missing->timeouts >= 5u);
    assert_int_equal(dxl_bus_servo(&g_bus, 1)->timeouts, 0);
    assert_true(dxl_bus_servo(&g_bus, 1)->replies >= 5u);
    assert_true(dxl_bus_servo(&g_bus, 3)->replies >= 5u);
    assert_int_equal(dxl_bus_servo(&g_bus, 3)->present_position, 503);
    assert_int_equal(g_bus.total.timeouts, missing->timeouts);

    /* A silent servo costs at most its timeout, never more. */
    n = g_sim.packet_count;
    for (k = 1u; k < n; ++k) {
        uint32_t gap = g_sim.packet_start_times[k] - g_sim.packet_start_times[k - 1u];
        if (gap > worst_gap) {
            worst_gap = gap;
        }
    }
    assert_true(worst_gap <= timeout_budget + 2u);
    assert_true(worst_gap > 200u); /* and it really waited for the reply window */
}

static void test_corrupted_reply_is_counted_and_not_stored(void **state)
{
    dxl_servo_t *servo;
    (void)state;
    setup_bus(0u, 0u, 1, 0);
    g_sim.servos[0].corrupt_next = 1u;
    assert_true(dxl_query_read(&g_bus, 1, DXL_ADDR_PRESENT_POSITION, 2));
    sim_run(&g_sim, &g_bus, 1000u, 1u);
    servo = dxl_bus_servo(&g_bus, 1);
    assert_int_equal(servo->corrupt, 1);
    assert_int_equal(servo->replies, 0);
    assert_int_equal(servo->present_position, 0);
    assert_int_equal(g_bus.total.corrupt, 1);
    assert_int_equal(g_bus.total.timeouts, 0);

    assert_true(dxl_query_read(&g_bus, 1, DXL_ADDR_PRESENT_POSITION, 2));
    sim_run(&g_sim, &g_bus, 1000u, 1u);
    assert_int_equal(servo->replies, 1);
    assert_int_equal(servo->present_position, 501);
}

static void test_late_reply_does_not_confuse_next_query(void **state)
{
    dxl_servo_t *fast;
    (void)state;
    /* Servo 1 answers after 1000 us, past the 600 us allowance: it is late, not missing. */
    setup_bus(0u, 0u, 2, 0);
    g_sim.servos[0].return_delay_us = 1000u;
    assert_true(dxl_query_read(&g_bus, 1, DXL_ADDR_PRESENT_POSITION, 2));
    assert_true(dxl_query_read(&g_bus, 2, DXL_ADDR_PRESENT_POSITION, 2));
    sim_run(&g_sim, &g_bus, 1500u, 1u);
    fast = dxl_bus_servo(&g_bus, 2);
    assert_int_equal(dxl_bus_servo(&g_bus, 1)->timeouts, 1);
    assert_int_equal(dxl_bus_servo(&g_bus, 1)->replies, 0);
    assert_int_equal(fast->replies, 1);
    /* Servo 1's 8-byte reply came in while the bus was idle; the next transfer discards it
     * instead of taking it for servo 2's answer. */
    assert_true(dxl_query_read(&g_bus, 2, DXL_ADDR_PRESENT_POSITION, 2));
    sim_run(&g_sim, &g_bus, 1000u, 1u);
    assert_int_equal(g_bus.total.stray_bytes, 8);
    assert_int_equal(fast->replies, 2);
    assert_int_equal(fast->corrupt, 0);
    assert_int_equal(fast->present_position, 502);
    assert_int_equal(g_bus.total.corrupt, 0);
}

static void test_reply_with_noise_before_it_is_accepted(void **state)
{
    const uint8_t noise[] = {0x00, 0x55, 0xFF};
    (void)state;
    setup_bus(0u, 0u, 1, 0);
    assert_true(dxl_query_read(&g_bus, 1, DXL_ADDR_PRESENT_POSITION, 2));
    sim_run(&g_sim, &g_bus, 85u, 1u);
    assert_int_equal(g_bus.state, DXL_STATE_RX);
    sim_inject(&g_sim, noise, sizeof noise);
    sim_run(&g_sim, &g_bus, 1000u, 1u);
    assert_int_equal(dxl_bus_servo(&g_bus, 1)->replies, 1);
    assert_int_equal(dxl_bus_servo(&g_bus, 1)->present_position, 501);
}

static void test_rings_wrap_around_in_order(void **state)
{
    int round;
    int i;
    size_t k = 0u;
    (void)state;
    setup_bus(0u, 0u, 5, 0);
    for (i = 0; i < (int)DXL_QUERY_QUEUE_LEN; ++i) {
        assert_true(dxl_query_ping(&g_bus, 1));
    }
    assert_false(dxl_query_ping(&g_bus, 1));
    assert_int_equal(g_bus.total.queue_full, 1);
    sim_run(&g_sim, &g_bus, 5000u, 1u);
    assert_true(dxl_bus_idle(&g_bus));
    k = packets_sent(&g_sim);
    assert_int_equal(k, DXL_QUERY_QUEUE_LEN);

    /* Rounds of 5 move head and tail past the end of the ring several times. */
    for (round = 0; round < 4; ++round) {
        for (i = 1; i <= 5; ++i) {
            assert_true(dxl_query_read(&g_bus, (uint8_t)i, DXL_ADDR_PRESENT_POSITION, 2));
        }
        sim_run(&g_sim, &g_bus, 3000u, 1u);
        assert_true(dxl_bus_idle(&g_bus));
        for (i = 1; i <= 5; ++i) {
            assert_int_equal(packet_id(&g_sim, k++), i);
        }
    }
    assert_int_equal(g_bus.total.queries_answered, DXL_QUERY_QUEUE_LEN + 20u);
    assert_int_equal(g_bus.total.timeouts, 0);
}

static void test_partial_uart_writes(void **state)
{
    (void)state;
    setup_bus(0u, 0u, 2, 0);
    g_sim.max_write = 3u;
    assert_true(dxl_query_read(&g_bus, 2, DXL_ADDR_PRESENT_POSITION, 6));
    sim_run(&g_sim, &g_bus, 1000u, 1u);
    assert_int_equal(dxl_bus_servo(&g_bus, 2)->replies, 1);
    assert_int_equal(dxl_bus_servo(&g_bus, 2)->present_position, 502);
    assert_int_equal(g_sim.log_len, 8);
}

static void test_clock_wrap_around(void **state)
{
    (void)state;
    setup_bus(0xFFFFF000u, 0u, 3, 3);
    dxl_bus_set_autopoll(&g_bus, DXL_ADDR_PRESENT_POSITION, 2);
    sim_run(&g_sim, &g_bus, 20000u, 1u);
    assert_true(g_sim.now < 0x10000u); /* the clock did wrap */
    assert_true(dxl_bus_servo(&g_bus, 3)->timeouts >= 10u);
    assert_true(dxl_bus_servo(&g_bus, 1)->replies >= 10u);
    assert_true(dxl_bus_servo(&g_bus, 2)->replies >= 10u);
}

static void test_status_return_level_decides_replies(void **state)
{
    const uint8_t on = 1u;
    dxl_config_t cfg = dxl_default_config();
    dxl_port_t port;
    (void)state;
    /* Level 1 on both sides: a WRITE is not answered and the master does not wait. */
    setup_bus(0u, 0u, 1, 0);
    assert_true(dxl_control_write(&g_bus, 1, DXL_ADDR_TORQUE_ENABLE, &on, 1));
    sim_run(&g_sim, &g_bus, 200u, 1u);
    assert_true(dxl_bus_idle(&g_bus));
    assert_int_equal(g_bus.total.timeouts + g_bus.total.replies, 0);

    /* Level 2: the WRITE's status packet is expected and arrives, error bits kept. */
    sim_init(&g_sim, 0u);
    sim_add_servo(&g_sim, 1, 0u)->status_return_level = 2u;
    port = sim_port(&g_sim);
    cfg.status_return_level = 2u;
    dxl_bus_init(&g_bus, &port, &cfg);
    assert_true(dxl_bus_add_servo(&g_bus, 1) >= 0);
    assert_true(dxl_control_write(&g_bus, 1, DXL_ADDR_TORQUE_ENABLE, &on, 1));
    sim_run(&g_sim, &g_bus, 500u, 1u);
    assert_int_equal(g_bus.total.replies, 1);
    assert_int_equal(g_bus.total.timeouts, 0);
    assert_int_equal(dxl_bus_servo(&g_bus, 1)->seen, 1);
    assert_int_equal(g_sim.servos[0].table[DXL_ADDR_TORQUE_ENABLE], 1);
}

static void test_error_bits_are_recorded(void **state)
{
    dxl_servo_t *servo;
    (void)state;
    setup_bus(0u, 0u, 1, 0);
    /* Reading past the table makes the emulated servo answer with the range error. */
    assert_true(dxl_query_read(&g_bus, 1, 48, 4));
    sim_run(&g_sim, &g_bus, 1000u, 1u);
    servo = dxl_bus_servo(&g_bus, 1);
    /* An error status carries no parameters: the error is recorded, nothing is stored. */
    assert_int_equal(servo->corrupt, 0);
    assert_int_equal(servo->replies, 1);
    assert_int_equal(servo->last_error, DXL_ERR_RANGE);
    assert_int_equal(servo->table[48], 0);
    assert_true(dxl_query_ping(&g_bus, 1));
    sim_run(&g_sim, &g_bus, 1000u, 1u);
    assert_int_equal(servo->last_error, 0);
    assert_int_equal(servo->error_bits_seen, DXL_ERR_RANGE);
    assert_int_equal(servo->replies, 2);
}

/* Status queries answered per 10 ms cycle on one bus of 10 servos: a SYNC_WRITE of goal
 * position and speed to all ten first, then round-robin reads of position, speed and load. */
static uint32_t queries_per_cycle(uint16_t return_delay_us)
{
    uint8_t ids[10];
    uint8_t data[40];
    int cycle;
    int i;
    setup_bus(0u, return_delay_us, 10, 0);
    for (i = 0; i < 10; ++i) {
        ids[i] = (uint8_t)(i + 1);
        dxl_put_u16(&data[i * 4], 512u);
        dxl_put_u16(&data[i * 4 + 2], 0u);
    }
    dxl_bus_set_autopoll(&g_bus, DXL_ADDR_PRESENT_POSITION, 6);
    for (cycle = 0; cycle < 20; ++cycle) {
        dxl_cycle_begin(&g_bus);
        assert_true(dxl_control_sync_write(&g_bus, DXL_ADDR_GOAL_POSITION, 4, ids, data, 10));
        sim_run(&g_sim, &g_bus, 10000u - 1u, 1u);
        g_sim.now += 1u;
    }
    assert_int_equal(g_bus.total.timeouts, 0);
    assert_int_equal(g_bus.total.control_sent, 20);
    return g_bus.last_cycle.queries_answered;
}

static void test_status_queries_fit_in_a_cycle(void **state)
{
    /* Wire time: SYNC_WRITE 58 bytes = 580 us; each query 8 + 12 bytes = 200 us plus the
     * servo's return delay. What is left of 10 ms bounds the count; a query straddling the
     * cycle boundary may land on either side. */
    const uint16_t delays[] = {0u, 20u, 100u, 500u};
    size_t i;
    (void)state;
    for (i = 0; i < sizeof delays / sizeof delays[0]; ++i) {
        uint32_t per_query = 200u + delays[i];
        uint32_t expected = (10000u - 580u) / per_query;
        uint32_t got = queries_per_cycle(delays[i]);
        printf("return delay %3u us: %2u status queries per 10 ms on one bus (model %u)\n",
               (unsigned)delays[i], (unsigned)got, (unsigned)expected);
        assert_true(got + 1u >= expected);
        assert_true(got <= expected + 1u);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_add_servo_rejects_duplicates_and_bad_ids),
        cmocka_unit_test(test_queue_rejects_malformed_packets),
        cmocka_unit_test(test_control_goes_before_queries),
        cmocka_unit_test(test_missing_servo_times_out_and_bus_moves_on),
        cmocka_unit_test(test_corrupted_reply_is_counted_and_not_stored),
        cmocka_unit_test(test_late_reply_does_not_confuse_next_query),
        cmocka_unit_test(test_reply_with_noise_before_it_is_accepted),
        cmocka_unit_test(test_rings_wrap_around_in_order),
        cmocka_unit_test(test_partial_uart_writes),
        cmocka_unit_test(test_clock_wrap_around),
        cmocka_unit_test(test_status_return_level_decides_replies),
        cmocka_unit_test(test_error_bits_are_recorded),
        cmocka_unit_test(test_status_queries_fit_in_a_cycle),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
