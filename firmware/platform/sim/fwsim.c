/*
 * fwsim.c - the simulator platform: virtual time advanced event by event, FIFO UART, timed
 * servo buses answered by the host's body, queued ADC samples, file storage (see fwsim.h).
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
#include "robot.h"
#include "sched.h"

static uint64_t sim_now_us;
static uint64_t sim_next_tick_us;
static uint8_t sim_rx_storage[FWSIM_RX_BUFFER];
static uint8_t sim_tx_storage[FWSIM_TX_BUFFER];
/* The rings' pointers and indices and the bus callback: protected from PC writes. */
static host_ring_t sim_rx FW_PROTECTED;
static host_ring_t sim_tx FW_PROTECTED;
static fwsim_bus_handler_t sim_bus_handler FW_PROTECTED;

typedef struct {
    uint64_t at_us;
    uint16_t values[FWSIM_ADC_CHANNELS];
} sim_adc_sample_t;

static sim_adc_sample_t sim_adc_queue[FWSIM_ADC_QUEUE];
static size_t sim_adc_head FW_PROTECTED;
static size_t sim_adc_count FW_PROTECTED;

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


static const fw_platform_t sim_platform = {
    sim_time_us, sim_clock_ns, sim_pc_read, sim_pc_write, sim_pc_tx_space,
    host_storage_read, host_storage_write, host_irq_lock, host_irq_unlock,
    host_image_firmware_build_id, host_image_firmware_regions,
};

/* The host_devices listener: hands the master's packet to the host's servos, in 64-bit time. */
static void sim_bus_listener(void *ctx, unsigned bus, const uint8_t *data, size_t n,
                             uint32_t end_us)
{
    uint64_t end = sim_now_us - (uint32_t)((uint32_t)sim_now_us - end_us);
    (void)ctx;
    if (sim_bus_handler != NULL) {
        sim_bus_handler(bus, data, n, end);
    }
}

int fwsim_init(const char *storage_path)
{
    if (host_storage_set_path(storage_path) != 0) {
        return -1;
    }
    sim_now_us = 0;
    sim_next_tick_us = FW_CYCLE_PERIOD_US;
    host_ring_init(&sim_rx, sim_rx_storage, sizeof sim_rx_storage);
    host_ring_init(&sim_tx, sim_tx_storage, sizeof sim_tx_storage);
    sim_adc_head = 0;
    sim_adc_count = 0;
    host_devices_init(sim_time_us);
    host_bus_set_listener(sim_bus_listener, NULL);
    if (fw_init(&sim_platform, &host_device_hooks) != 0) {
        return -1;
    }
    fw_app_init();
    fw_start();
    return 0;
}

/* The interrupts of the robot: ADC conversions that are due, then the bus lines. */
static void sim_interrupts(void)
{
    while (sim_adc_count > 0 && sim_adc_queue[sim_adc_head].at_us <= sim_now_us) {
        const sim_adc_sample_t *s = &sim_adc_queue[sim_adc_head];
        unsigned c;
        for (c = 0; c < FWSIM_ADC_CHANNELS; c++) {
            host_adc_set(c, s->values[c]);
        }
        robot_adc_sample();
        sim_adc_head = (sim_adc_head + 1u) % FWSIM_ADC_QUEUE;
        sim_adc_count--;
    }
    (void)host_bus_service();
    robot_bus_poll();
}

static uint64_t sim_next_event(uint64_t target)
{
    uint64_t next = target < sim_next_tick_us ? target : sim_next_tick_us;
    uint32_t bus_in = host_bus_next_event_in();
    if (bus_in != UINT32_MAX && sim_now_us + bus_in < next) {
        next = sim_now_us + bus_in;
    }
    if (sim_adc_count > 0 && sim_adc_queue[sim_adc_head].at_us < next) {
        next = sim_adc_queue[sim_adc_head].at_us;
    }
    /* The bus master's reply timeouts are its own: poll often enough to notice them. */
    if (sim_now_us + FWSIM_POLL_US < next) {
        next = sim_now_us + FWSIM_POLL_US;
    }
    return next > sim_now_us ? next : sim_now_us + 1u;
}

void fwsim_advance_us(uint32_t us)
{
    uint64_t target = sim_now_us + us;
    for (;;) {
        sim_interrupts();
        /* Bytes that arrived before the tick are handled before its cycle, as on the robot. */
        fw_poll();
        if (sim_now_us == sim_next_tick_us) {
            sched_timer_tick();
            fw_poll();
            sim_next_tick_us += FW_CYCLE_PERIOD_US;
            robot_bus_poll(); /* start the packets the cycle queued at once */
        }
        if (sim_now_us >= target) {
            return;
        }
        sim_now_us = sim_next_event(target);
    }
}

void fwsim_set_bus_handler(fwsim_bus_handler_t handler)
{
    sim_bus_handler = handler;
}

int fwsim_bus_reply(unsigned bus, const uint8_t *data, size_t n, uint64_t start_us)
{
    return host_bus_deliver(bus, data, n, (uint32_t)start_us);
}

size_t fwsim_adc_feed(const uint16_t *samples, size_t count, uint64_t first_us,
                      uint32_t period_us)
{
    size_t k;
    if (samples == NULL) {
        return 0;
    }
    for (k = 0; k < count && sim_adc_count < FWSIM_ADC_QUEUE; k++) {
        sim_adc_sample_t *s =
            &sim_adc_queue[(sim_adc_head + sim_adc_count) % FWSIM_ADC_QUEUE];
        unsigned c;
        s->at_us = first_us + (uint64_t)period_us * k;
        for (c = 0; c < FWSIM_ADC_CHANNELS; c++) {
            s->values[c] = samples[k * FWSIM_ADC_CHANNELS + c];
        }
        sim_adc_count++;
    }
    return k;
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
