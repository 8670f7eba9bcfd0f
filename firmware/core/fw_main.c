/*
 * fw_main.c - start-up, the control cycle and the core's own parameters (see fw_main.h).
 *
 * The control cycle does little yet: it counts, blinks the heartbeat, warns about overruns
 * and slow cycles, and calls the hooks later modules register with sched_add_hook().
 */
#include "fw_main.h"

#include "agent.h"
#include "fw_config.h"
#include "log.h"
#include "param.h"
#include "sched.h"

FW_IDENTITY("humanoid-core", "0.1.0");

volatile fw_flags_t fw_flags;
volatile uint8_t fw_led_on;

static uint16_t fw_led_blink_ms;
static uint8_t fw_warn_overruns;
static float fw_cycle_warn_fraction;
static uint32_t fw_cycle_period_us;

static const param_def_t fw_params[] = {
    PARAM_U16("core.led_blink_ms", fw_led_blink_ms, 20, 5000, 500, PARAM_FLAG_PERSISTENT, "ms",
              "Half period of the heartbeat LED"),
    PARAM_BOOL("core.warn_overruns", fw_warn_overruns, 1, PARAM_FLAG_PERSISTENT,
               "Log a warning in the cycle after a timer overrun"),
    PARAM_F32("core.cycle_warn_fraction", fw_cycle_warn_fraction, 0.05f, 1.0f, 0.8f,
              PARAM_FLAG_PERSISTENT, "",
              "Log a warning when a cycle's compute time sets a new maximum above this share of "
              "the period"),
    PARAM_U32("core.cycle_period_us", fw_cycle_period_us, FW_CYCLE_PERIOD_US, FW_CYCLE_PERIOD_US,
              FW_CYCLE_PERIOD_US, PARAM_FLAG_READ_ONLY, "us", "Control-cycle period of this build"),
};

static uint32_t fw_led_elapsed_us;
static uint32_t fw_overruns_seen;
static uint32_t fw_max_warned_ns;

/* The humanoid needs every hook, the agent's optional ones too (its ADC interrupt and
 * its stored parameters depend on them). */
static int platform_complete(const fw_platform_t *p, const fw_devices_t *d)
{
    return p != 0 && p->time_us && p->clock_ns && p->pc_read && p->pc_write && p->pc_tx_space &&
           p->storage_read && p->storage_write && p->irq_lock && p->irq_unlock && p->build_id &&
           p->mem_regions && d != 0 && d->bus_count && d->bus_write && d->bus_read &&
           d->bus_busy && d->adc_read;
}

/* The core's own share of the control cycle. */
static void fw_core_cycle(void)
{
    uint32_t overruns = sched_stats.overruns;
    fw_led_elapsed_us += FW_CYCLE_PERIOD_US;
    if (fw_led_elapsed_us >= (uint32_t)fw_led_blink_ms * 1000u) {
        fw_led_elapsed_us = 0;
        fw_led_on = (uint8_t)!fw_led_on;
    }
    if (overruns != fw_overruns_seen) {
        if (fw_warn_overruns) {
            log_printf(LOG_LEVEL_WARNING, "%lu timer overrun(s), %lu in total",
                       (unsigned long)(overruns - fw_overruns_seen), (unsigned long)overruns);
        }
        fw_overruns_seen = overruns;
    }
}

/* After the cycle was timed: warn about a new slowest cycle that eats into the budget. */
static void fw_check_cycle_time(void)
{
    uint32_t max_ns = sched_stats.max_cycle_ns;
    float limit_ns = fw_cycle_warn_fraction * (float)FW_CYCLE_PERIOD_US * 1000.0f;
    if (max_ns > fw_max_warned_ns && (float)max_ns > limit_ns) {
        fw_max_warned_ns = max_ns;
        /* One unit: the compute time in microseconds to the nanosecond, beside the period. */
        log_printf(LOG_LEVEL_WARNING, "slowest cycle so far: %lu.%03lu us of %lu us",
                   (unsigned long)(max_ns / 1000u), (unsigned long)(max_ns % 1000u),
                   (unsigned long)FW_CYCLE_PERIOD_US);
    }
}

int fw_init(const fw_platform_t *platform, const fw_devices_t *devices)
{
    if (!platform_complete(platform, devices)) {
        return -1;
    }
    fw_flags.torque_on = 0;
    fw_flags.estop = 0;
    fw_flags.calibrating = 0;
    fw_flags.link_up = 0;
    fw_flags.mode = 0;
    fw_led_on = 0;
    fw_led_elapsed_us = 0;
    fw_overruns_seen = 0;
    fw_max_warned_ns = 0;

    fw_devices_install(devices);
    (void)agent_init(platform); /* cannot fail: platform_complete() checked more */
    (void)PARAM_REGISTER_TABLE(fw_params);
    (void)sched_add_hook(fw_core_cycle);
    return 0;
}

void fw_start(void)
{
    /* Only now is the parameter set complete: a stored image covers the application's
     * parameters too, and its hash would not match the core's alone. */
    if (param_load() == FW_OK) {
        log_printf(LOG_LEVEL_INFO, "firmware started, parameters loaded from storage");
    } else {
        log_printf(LOG_LEVEL_INFO, "firmware started, default parameters");
    }
}

void fw_poll(void)
{
    agent_poll();
    if (sched_cycle_due()) {
        sched_run_cycle();
        fw_check_cycle_time();
        agent_cycle_end();
    }
}

void fw_link_changed(int up)
{
    fw_flags.link_up = up ? 1u : 0u;
    agent_link_changed();
}
