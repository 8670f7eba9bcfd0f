/*
 * fwsim.c - the simulator platform: virtual time, FIFO UART, file storage (see fwsim.h).
 */
#define _POSIX_C_SOURCE 200809L
#include "fwsim.h"

#include <time.h>

#include "fw_app.h"
#include "fw_config.h"
#include "fw_main.h"
#include "fw_platform.h"
#include "host_devices.h"
#include "host_image.h"
#include "host_ring.h"
#include "host_storage.h"
#include "sched.h"

static uint64_t sim_now_us;
static uint64_t sim_next_tick_us;
static uint8_t sim_rx_storage[FWSIM_RX_BUFFER];
static uint8_t sim_tx_storage[FWSIM_TX_BUFFER];
static host_ring_t sim_rx;
static host_ring_t sim_tx;

static uint32_t sim_time_us(void)
{
    return (uint32_t)sim_now_us;
}

static uint32_t sim_clock_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (uint32_t)((uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec);
}

static size_t sim_pc_read(uint8_t *buf, size_t max)
{
    return host_ring_get(&sim_rx, buf, max);
}

static size_t sim_pc_write(const uint8_t *buf, size_t n)
{
    return host_ring_put(&sim_tx, buf, n);
}

static size_t sim_pc_tx_space(void)
{
    return host_ring_space(&sim_tx);
}

/* The host calls us from one thread and ticks are raised between polls: nothing to lock. */
static void sim_irq_lock(void)
{
}

static void sim_irq_unlock(void)
{
}

static size_t sim_build_id(uint8_t *out, size_t max)
{
    return host_image_build_id(&fw_identity, out, max);
}

static size_t sim_mem_regions(fw_mem_region_t *out, size_t max)
{
    return host_image_regions(&fw_identity, out, max);
}

static const fw_platform_t sim_platform = {
    sim_time_us,      sim_clock_ns,       sim_pc_read,       sim_pc_write,
    sim_pc_tx_space,  host_bus_count,     host_bus_write,    host_bus_read,
    host_bus_busy,    host_adc_read,      host_storage_read, host_storage_write,
    sim_irq_lock,     sim_irq_unlock,     sim_build_id,      sim_mem_regions,
};

int fwsim_init(const char *storage_path)
{
    if (host_storage_set_path(storage_path) != 0) {
        return -1;
    }
    sim_now_us = 0;
    sim_next_tick_us = FW_CYCLE_PERIOD_US;
    host_ring_init(&sim_rx, sim_rx_storage, sizeof sim_rx_storage);
    host_ring_init(&sim_tx, sim_tx_storage, sizeof sim_tx_storage);
    host_devices_init();
    if (fw_init(&sim_platform) != 0) {
        return -1;
    }
    fw_app_init();
    return 0;
}

void fwsim_advance_us(uint32_t us)
{
    uint64_t target = sim_now_us + us;
    while (sim_next_tick_us <= target) {
        sim_now_us = sim_next_tick_us;
        /* Bytes that arrived before the tick are handled before its cycle, as on the robot. */
        fw_poll();
        sched_timer_tick();
        fw_poll();
        sim_next_tick_us += FW_CYCLE_PERIOD_US;
    }
    sim_now_us = target;
    fw_poll();
}

uint64_t fwsim_time_us(void)
{
    return sim_now_us;
}

size_t fwsim_pc_to_fw(const uint8_t *data, size_t n)
{
    return host_ring_put(&sim_rx, data, n);
}

size_t fwsim_fw_to_pc(uint8_t *out, size_t max)
{
    return host_ring_get(&sim_tx, out, max);
}
