/*
 * test_sched.c - the timer flag and overrun rule, cycle counting and compute-time statistics,
 * uptime, and the hook list.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "sched.h"
#include "test_platform.h"

static unsigned hook_calls[2];
static unsigned order[4];
static unsigned order_n;

static void hook_a(void)
{
    hook_calls[0]++;
    order[order_n++ % 4] = 0;
}

static void hook_b(void)
{
    hook_calls[1]++;
    order[order_n++ % 4] = 1;
}

static int setup(void **state)
{
    (void)state;
    tp_reset();
    fw_platform_install(tp_platform());
    sched_init();
    hook_calls[0] = hook_calls[1] = 0;
    order_n = 0;
    return 0;
}

static void test_no_cycle_without_tick(void **state)
{
    (void)state;
    assert_int_equal(sched_cycle_due(), 0);
    sched_timer_tick();
    assert_int_equal(sched_cycle_due(), 1);
    assert_int_equal(sched_cycle_due(), 0); /* taking the cycle clears the flag */
    assert_int_equal(sched_stats.overruns, 0);
}

static void test_overrun_when_flag_still_set(void **state)
{
    (void)state;
    sched_timer_tick();
    sched_timer_tick(); /* the cycle of the first tick has not started: overrun */
    sched_timer_tick();
    assert_int_equal(sched_stats.overruns, 2);
    /* The overrun ticks' cycles are skipped: only one cycle is due. */
    assert_int_equal(sched_cycle_due(), 1);
    assert_int_equal(sched_cycle_due(), 0);
    sched_timer_tick();
    assert_int_equal(sched_stats.overruns, 2);
    assert_int_equal(sched_cycle_due(), 1);
}

static void test_cycle_runs_hooks_in_order_and_times_them(void **state)
{
    (void)state;
    assert_int_equal(sched_add_hook(hook_a), 0);
    assert_int_equal(sched_add_hook(hook_b), 0);
    assert_int_equal(sched_add_hook(NULL), -1);
    tp_clock_step_ns = 1500; /* each clock reading advances 1.5 us */
    sched_run_cycle();
    assert_int_equal(sched_stats.cycle_counter, 1);
    assert_int_equal(hook_calls[0], 1);
    assert_int_equal(hook_calls[1], 1);
    assert_int_equal(order[0], 0);
    assert_int_equal(order[1], 1);
    assert_int_equal(sched_stats.last_cycle_ns, 1500);
    assert_int_equal(sched_stats.max_cycle_ns, 1500);
    tp_clock_step_ns = 500;
    sched_run_cycle();
    assert_int_equal(sched_stats.last_cycle_ns, 500);
    assert_int_equal(sched_stats.max_cycle_ns, 1500);
    assert_int_equal(sched_stats.cycle_counter, 2);
}

static void test_timing_across_clock_wrap(void **state)
{
    (void)state;
    tp_clock_ns = 0xFFFFFF00u;
    tp_clock_step_ns = 0x200;
    sched_run_cycle();
    assert_int_equal(sched_stats.last_cycle_ns, 0x200);
}

static void test_hook_table_full(void **state)
{
    unsigned i;
    (void)state;
    for (i = 0; i < FW_CYCLE_HOOKS_MAX; i++) {
        assert_int_equal(sched_add_hook(hook_a), 0);
    }
    assert_int_equal(sched_add_hook(hook_b), -1);
    sched_run_cycle();
    assert_int_equal(hook_calls[0], FW_CYCLE_HOOKS_MAX);
    assert_int_equal(hook_calls[1], 0);
}

static void test_uptime_carries_remainder_and_wraps(void **state)
{
    unsigned i;
    (void)state;
    for (i = 0; i < 10; i++) {
        tp_time_us += 300; /* 3 ms in 0.3 ms steps: no drift from truncation */
        sched_update_uptime();
    }
    assert_int_equal(sched_stats.uptime_ms, 3);
    tp_time_us = 0xFFFFFC18u; /* 1 ms before the wrap */
    fw_platform_install(tp_platform());
    sched_init();
    tp_time_us = 1000;        /* 2 ms later, after the wrap */
    sched_update_uptime();
    assert_int_equal(sched_stats.uptime_ms, 2);
}

static void test_init_resets_everything(void **state)
{
    (void)state;
    assert_int_equal(sched_add_hook(hook_a), 0);
    sched_timer_tick();
    sched_timer_tick();
    sched_run_cycle();
    fw_platform_install(tp_platform());
    sched_init();
    assert_int_equal(sched_stats.overruns, 0);
    assert_int_equal(sched_stats.cycle_counter, 0);
    assert_int_equal(sched_cycle_due(), 0);
    sched_run_cycle();
    assert_int_equal(hook_calls[0], 1); /* the hook list was emptied */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_no_cycle_without_tick, setup),
        cmocka_unit_test_setup(test_overrun_when_flag_still_set, setup),
        cmocka_unit_test_setup(test_cycle_runs_hooks_in_order_and_times_them, setup),
        cmocka_unit_test_setup(test_timing_across_clock_wrap, setup),
        cmocka_unit_test_setup(test_hook_table_full, setup),
        cmocka_unit_test_setup(test_uptime_carries_remainder_and_wraps, setup),
        cmocka_unit_test_setup(test_init_resets_everything, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
