/*
 * test_host_bus.c - the host platforms' timed servo-bus line (host_devices), which the robot
 * layer's bus master runs on in the simulator and the POSIX program: byte timing of a
 * transmission, hand-over to the listener when the line goes quiet, reply bytes readable only
 * once they have arrived, replies that cannot overtake each other, refusal when full.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "host_devices.h"

static uint32_t now_us;
static uint8_t heard[64];
static size_t heard_len;
static uint32_t heard_end;
static unsigned heard_bus;
static unsigned handovers;

static uint32_t clock_us(void) { return now_us; }

static void listener(void *ctx, unsigned bus, const uint8_t *data, size_t n, uint32_t end_us)
{
    (void)ctx;
    memcpy(heard, data, n);
    heard_len = n;
    heard_end = end_us;
    heard_bus = bus;
    handovers++;
}

static int setup(void **state)
{
    (void)state;
    now_us = 0xFFFFFF00u; /* close to the wrap of the u32 clock, on purpose */
    heard_len = 0;
    handovers = 0;
    host_devices_init(clock_us);
    host_bus_set_listener(listener, NULL);
    return 0;
}

static void test_a_transmission_takes_its_byte_times_then_reaches_the_servos(void **state)
{
    const uint8_t ping[6] = {0xFF, 0xFF, 1, 2, 1, 0xFB};
    uint32_t start = now_us;
    (void)state;
    assert_int_equal(host_bus_write(1, ping, sizeof ping), sizeof ping);
    assert_true(host_bus_busy(1));
    assert_false(host_bus_busy(0));
    assert_int_equal(host_bus_next_event_in(), 60u);
    now_us = start + 59u;
    assert_int_equal(host_bus_service(), 0u);
    assert_true(host_bus_busy(1));
    now_us = start + 60u;
    assert_true(host_bus_busy(1)); /* not handed over yet: the servos have not seen it */
    assert_int_equal(host_bus_service(), 1u);
    assert_false(host_bus_busy(1));
    assert_int_equal(heard_bus, 1u);
    assert_int_equal(heard_len, sizeof ping);
    assert_memory_equal(heard, ping, sizeof ping);
    assert_int_equal(heard_end, start + 60u);
    assert_int_equal(host_bus_next_event_in(), UINT32_MAX);
}

static void test_reply_bytes_are_readable_only_once_arrived(void **state)
{
    const uint8_t a[3] = {1, 2, 3}, b[2] = {4, 5};
    uint8_t got[8];
    uint32_t start = now_us;
    (void)state;
    assert_int_equal(host_bus_deliver(0, a, sizeof a, start + 100u), 0);
    /* A second reply said to start earlier still queues behind the first. */
    assert_int_equal(host_bus_deliver(0, b, sizeof b, start + 90u), 0);
    assert_int_equal(host_bus_next_event_in(), 150u); /* the last byte: 100 + 5 * 10 */
    now_us = start + 109u;
    assert_int_equal(host_bus_read(0, got, sizeof got), 0u);
    now_us = start + 120u;
    assert_int_equal(host_bus_read(0, got, sizeof got), 2u);
    assert_int_equal(got[0], 1);
    assert_int_equal(got[1], 2);
    now_us = start + 150u;
    assert_int_equal(host_bus_read(0, got, sizeof got), 3u);
    assert_int_equal(got[0], 3);
    assert_int_equal(got[2], 5);
    assert_int_equal(host_bus_read(1, got, sizeof got), 0u);
}

static void test_bad_requests_are_refused_and_lose_nothing(void **state)
{
    static uint8_t big[HOST_BUS_RX_CAPACITY + 1u];
    uint8_t got[4];
    const uint8_t one = 7;
    (void)state;
    assert_int_equal(host_bus_deliver(2, &one, 1, now_us), -1);
    assert_int_equal(host_bus_deliver(0, big, sizeof big, now_us), -1);
    assert_int_equal(host_bus_deliver(0, &one, 1, now_us), 0);
    now_us += 10u;
    assert_int_equal(host_bus_read(0, got, sizeof got), 1u);
    assert_int_equal(got[0], 7);
    assert_int_equal(host_bus_write(5, &one, 1), 0u);
    assert_false(host_bus_busy(5));
    assert_int_equal(host_bus_read(5, got, sizeof got), 0u);
}

static void test_without_a_listener_the_line_is_silent_but_still_timed(void **state)
{
    const uint8_t bytes[4] = {0xFF, 0xFF, 0xFE, 0x02};
    uint8_t got[4];
    (void)state;
    host_bus_set_listener(NULL, NULL);
    assert_int_equal(host_bus_write(0, bytes, sizeof bytes), sizeof bytes);
    now_us += 39u;
    (void)host_bus_service();
    assert_true(host_bus_busy(0));
    now_us += 1u;
    assert_int_equal(host_bus_service(), 1u);
    assert_false(host_bus_busy(0));
    assert_int_equal(handovers, 0u);
    assert_int_equal(host_bus_read(0, got, sizeof got), 0u);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_a_transmission_takes_its_byte_times_then_reaches_the_servos,
                               setup),
        cmocka_unit_test_setup(test_reply_bytes_are_readable_only_once_arrived, setup),
        cmocka_unit_test_setup(test_bad_requests_are_refused_and_lose_nothing, setup),
        cmocka_unit_test_setup(test_without_a_listener_the_line_is_silent_but_still_timed, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
