/*
 * fwsim.c - the simulator platform: virtual time advanced event by event, FIFO UART, timed
 * servo buses answered by the host's body, queued ADC samples, file storage (see fwsim.h).
 */
#define _POSIX_C_SOURCE 200809L
#include "fwsim.h"

#include <string.h>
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

typedef struct {
    uint8_t request[FWSIM_CANNED_REQUEST];
    uint8_t reply[FWSIM_CANNED_REPLY];
    uint32_t delay_us;
    uint32_t hits;
    /* Live servos (fwsim_bus_canned_servos): where the present values come from. */
    uint32_t index[3];
    double coefficient[4];
    uint16_t overload_at;
    uint16_t present[3];
} sim_canned_t;

/* Per bus: the host's standing answers to exact requests (see fwsim_bus_canned). */
typedef struct {
    size_t count;
    size_t request_len;
    size_t reply_len;
    /* Live servos: the host's arrays and the polled bytes of the present values. */
    const double *source[3];
    size_t first;
    size_t length;
    int live;
    sim_canned_t records[FWSIM_CANNED_MAX];
} sim_canned_table_t;

static sim_canned_table_t sim_canned[HOST_BUS_COUNT];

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
    host_image_firmware_build_id, host_image_firmware_regions, host_mem_accessible,
};

/* Round half to even of 0 <= x < 2^52 without libm (the default rounding mode does it). */
static double sim_round_even(double x)
{
    const double big = 4503599627370496.0; /* 2^52 */
    volatile double shifted = x + big;
    return shifted - big;
}

/* A signed value in RX units: magnitude rounded and capped at 1023, bit 10 when negative. */
static uint16_t sim_rx_signed(double value)
{
    double magnitude = sim_round_even(value < 0.0 ? -value : value);
    uint16_t out = (uint16_t)(magnitude > 1023.0 ? 1023.0 : magnitude);
    return (uint16_t)(out | (value < -0.5 ? 0x400u : 0u));
}

/* A live servo's reply tail from its present values now: error, the polled bytes, checksum,
 * as the host's emulator computes them. */
static void sim_canned_live_reply(const sim_canned_table_t *t, sim_canned_t *r)
{
    double units = r->coefficient[1] * t->source[0][r->index[0]] + r->coefficient[0];
    double speed = t->source[1][r->index[1]] / r->coefficient[2];
    double load = t->source[2][r->index[2]] / r->coefficient[3] * 1023.0;
    uint8_t bytes[6];
    uint8_t *tail = r->reply + t->reply_len - (t->length + 2u);
    unsigned sum = 0;
    size_t i;
    units = units < 0.0 ? 0.0 : sim_round_even(units > 1023.5 ? 1023.0 : units);
    r->present[0] = (uint16_t)(units > 1023.0 ? 1023.0 : units);
    r->present[1] = sim_rx_signed(speed);
    r->present[2] = sim_rx_signed(load);
    for (i = 0; i < 3u; i++) {
        bytes[2u * i] = (uint8_t)(r->present[i] & 0xFFu);
        bytes[2u * i + 1u] = (uint8_t)(r->present[i] >> 8);
    }
    tail[0] = (r->overload_at != 0u && (r->present[2] & 0x3FFu) >= r->overload_at) ? 0x20u : 0u;
    memcpy(tail + 1, bytes + t->first, t->length);
    for (i = 2; i + 1u < t->reply_len; i++) {
        sum += r->reply[i];
    }
    r->reply[t->reply_len - 1u] = (uint8_t)(~sum & 0xFFu);
}

/* A canned reply for this transmission, if the host left one: 1 = answered here. */
static int sim_bus_canned_answer(unsigned bus, const uint8_t *data, size_t n, uint64_t end)
{
    sim_canned_table_t *t = &sim_canned[bus];
    size_t i;
    if (n != t->request_len) {
        return 0;
    }
    for (i = 0; i < t->count; i++) {
        sim_canned_t *r = &t->records[i];
        if (memcmp(r->request, data, n) == 0) {
            if (t->live) {
                sim_canned_live_reply(t, r);
            }
            if (host_bus_deliver(bus, r->reply, t->reply_len, (uint32_t)(end + r->delay_us)) !=
                0) {
                return 0; /* the host's own path reports the refusal */
            }
            r->hits++;
            return 1;
        }
    }
    return 0;
}

/* The host_devices listener: hands the master's packet to the host's servos, in 64-bit time. */
static void sim_bus_listener(void *ctx, unsigned bus, const uint8_t *data, size_t n,
                             uint32_t end_us)
{
    uint64_t end = sim_now_us - (uint32_t)((uint32_t)sim_now_us - end_us);
    (void)ctx;
    if (sim_bus_handler == NULL || bus >= HOST_BUS_COUNT) {
        return;
    }
    if (!sim_bus_canned_answer(bus, data, n, end)) {
        sim_bus_handler(bus, data, n, end);
    }
}

int fwsim_bus_canned(unsigned bus, const uint8_t *records, size_t count, size_t request_len,
                     size_t reply_len, const uint32_t *delays_us, uint32_t *hits_out)
{
    sim_canned_table_t *t;
    size_t i;
    size_t replaced;
    if (bus >= HOST_BUS_COUNT) {
        return -1;
    }
    t = &sim_canned[bus];
    replaced = t->count;
    for (i = 0; i < replaced && hits_out != NULL; i++) {
        hits_out[i] = t->records[i].hits;
    }
    t->count = 0;
    if (count > FWSIM_CANNED_MAX || (count > 0 && (records == NULL || delays_us == NULL ||
                                                   request_len == 0 ||
                                                   request_len > FWSIM_CANNED_REQUEST ||
                                                   reply_len > FWSIM_CANNED_REPLY))) {
        return -1;
    }
    for (i = 0; i < count; i++) {
        const uint8_t *rec = records + i * (request_len + reply_len);
        sim_canned_t *r = &t->records[i];
        memcpy(r->request, rec, request_len);
        memcpy(r->reply, rec + request_len, reply_len);
        r->delay_us = delays_us[i];
        r->hits = 0;
    }
    t->request_len = request_len;
    t->reply_len = reply_len;
    t->live = 0;
    t->count = count;
    return (int)replaced;
}

int fwsim_bus_canned_servos(unsigned bus, const double *position, const double *velocity,
                            const double *force, const uint32_t *index,
                            const double *coefficients, const uint16_t *overload_at,
                            size_t first, size_t length)
{
    sim_canned_table_t *t;
    size_t i;
    if (bus >= HOST_BUS_COUNT) {
        return -1;
    }
    t = &sim_canned[bus];
    if (position == NULL || velocity == NULL || force == NULL || index == NULL ||
        coefficients == NULL || overload_at == NULL || length == 0 || first + length > 6u ||
        t->reply_len != length + 6u) {
        return -1;
    }
    t->source[0] = position;
    t->source[1] = velocity;
    t->source[2] = force;
    t->first = first;
    t->length = length;
    for (i = 0; i < t->count; i++) {
        sim_canned_t *r = &t->records[i];
        memcpy(r->index, index + 3u * i, sizeof r->index);
        memcpy(r->coefficient, coefficients + 4u * i, sizeof r->coefficient);
        r->overload_at = overload_at[i];
        r->present[0] = r->present[1] = r->present[2] = 0;
    }
    t->live = 1;
    return (int)t->count;
}

int fwsim_bus_canned_present(unsigned bus, uint16_t *present_out)
{
    const sim_canned_table_t *t;
    size_t i;
    if (bus >= HOST_BUS_COUNT || present_out == NULL) {
        return -1;
    }
    t = &sim_canned[bus];
    for (i = 0; i < t->count; i++) {
        memcpy(present_out + 3u * i, t->records[i].present, sizeof t->records[i].present);
    }
    return (int)t->count;
}

int fwsim_bus_canned_tails(unsigned bus, const uint8_t *tails, size_t tail_len,
                           uint32_t *hits_out)
{
    sim_canned_table_t *t;
    size_t i;
    if (bus >= HOST_BUS_COUNT || tail_len > sim_canned[bus].reply_len) {
        return -1;
    }
    t = &sim_canned[bus];
    for (i = 0; i < t->count; i++) {
        sim_canned_t *r = &t->records[i];
        if (hits_out != NULL) {
            hits_out[i] = r->hits;
        }
        r->hits = 0;
        if (tails != NULL) {
            memcpy(r->reply + t->reply_len - tail_len, tails + i * tail_len, tail_len);
        }
    }
    return (int)t->count;
}

static void sim_canned_clear(void)
{
    unsigned bus;
    for (bus = 0; bus < HOST_BUS_COUNT; bus++) {
        sim_canned[bus].count = 0;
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
    sim_canned_clear();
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
    sim_canned_clear();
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

size_t fwsim_adc_feed_sensed(const double *truth, const double *offset, const double *scale,
                             const double *drift, const double *noise, size_t count,
                             uint64_t first_us, uint32_t period_us)
{
    size_t k;
    if (truth == NULL || offset == NULL || scale == NULL || drift == NULL || noise == NULL) {
        return 0;
    }
    for (k = 0; k < count && sim_adc_count < FWSIM_ADC_QUEUE; k++) {
        sim_adc_sample_t *s =
            &sim_adc_queue[(sim_adc_head + sim_adc_count) % FWSIM_ADC_QUEUE];
        unsigned c;
        s->at_us = first_us + (uint64_t)period_us * k;
        for (c = 0; c < FWSIM_ADC_CHANNELS; c++) {
            double level = offset[c] + truth[c] * scale[c];
            double value = (level + drift[k * FWSIM_ADC_CHANNELS + c]) +
                           noise[k * FWSIM_ADC_CHANNELS + c];
            /* Rounded half to even and clipped to the 10-bit range, as the host does. */
            value = value < 0.0 ? 0.0 : sim_round_even(value > 2048.0 ? 2048.0 : value);
            s->values[c] = (uint16_t)(value > 1023.0 ? 1023.0 : value);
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
