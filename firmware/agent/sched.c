/*
 * sched.c - timer flag, overrun counting and cycle timing (see sched.h).
 */
#include "sched.h"

#include "fw_config.h"

volatile sched_stats_t sched_stats;
volatile uint8_t sched_timer_flag;

static sched_hook_t sched_hooks[FW_CYCLE_HOOKS_MAX] FW_PROTECTED;
static unsigned sched_hook_count FW_PROTECTED;
static uint32_t sched_last_time_us;
static uint32_t sched_uptime_rem_us; /* microseconds not yet counted in uptime_ms */

void sched_init(void)
{
    unsigned i;
    sched_stats.cycle_counter = 0;
    sched_stats.last_cycle_ns = 0;
    sched_stats.max_cycle_ns = 0;
    sched_stats.overruns = 0;
    sched_stats.uptime_ms = 0;
    sched_timer_flag = 0;
    for (i = 0; i < FW_CYCLE_HOOKS_MAX; i++) {
        sched_hooks[i] = 0;
    }
    sched_hook_count = 0;
    sched_last_time_us = fw_platform()->time_us();
    sched_uptime_rem_us = 0;
}

void sched_timer_tick(void)
{
    if (sched_timer_flag) {
        sched_stats.overruns++;
    } else {
        sched_timer_flag = 1;
    }
}

int sched_cycle_due(void)
{
    /*
     * No lock needed: the tick only ever sets a clear flag, so once the main loop has seen it
     * set, nothing but the main loop changes it.
     */
    if (!sched_timer_flag) {
        return 0;
    }
    sched_timer_flag = 0;
    return 1;
}

int sched_cycle_waiting(void)
{
    return sched_timer_flag != 0;
}

int sched_add_hook(sched_hook_t hook)
{
    if (hook == 0 || sched_hook_count >= FW_CYCLE_HOOKS_MAX) {
        return -1;
    }
    sched_hooks[sched_hook_count++] = hook;
    return 0;
}

void sched_run_cycle(void)
{
    uint32_t start = fw_platform_clock_ns();
    uint32_t elapsed;
    unsigned i;

    sched_stats.cycle_counter++;
    for (i = 0; i < sched_hook_count; i++) {
        sched_hooks[i]();
    }
    /* Unsigned subtraction stays right across one wrap of the clock. */
    elapsed = fw_platform_clock_ns() - start;
    sched_stats.last_cycle_ns = elapsed;
    if (elapsed > sched_stats.max_cycle_ns) {
        sched_stats.max_cycle_ns = elapsed;
    }
}

void sched_update_uptime(void)
{
    uint32_t now = fw_platform()->time_us();
    uint32_t delta = now - sched_last_time_us;
    sched_last_time_us = now;
    /* Carry the sub-millisecond remainder so uptime does not drift when polled often. */
    delta += sched_uptime_rem_us;
    sched_stats.uptime_ms += delta / 1000u;
    sched_uptime_rem_us = delta % 1000u;
}
