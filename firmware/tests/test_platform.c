/*
 * test_platform.c - the in-memory test platform (see test_platform.h).
 */
#include "test_platform.h"

#include <setjmp.h>
#include <stdarg.h>
#include <string.h>

#include <cmocka.h>

#include "fw_main.h"
#include "sched.h"

uint32_t tp_time_us;
uint32_t tp_clock_ns;
uint32_t tp_clock_step_ns;
uint8_t tp_storage[TP_STORAGE_SIZE];
int tp_storage_fail;
unsigned tp_storage_writes;
unsigned tp_lock_depth;
unsigned tp_locks_taken;
size_t tp_tx_limit;
fw_mem_region_t tp_regions[FW_MEM_REGIONS_MAX];
size_t tp_region_count;
uintptr_t tp_hole_start;
size_t tp_hole_length;
tp_memory_t tp_mem;
host_ring_t tp_rx;
host_ring_t tp_tx;

static uint8_t rx_storage[8192];
static uint8_t tx_storage[TP_TX_SIZE];
static frame_decoder_t reply_decoder;
static uint8_t wire[FRAME_WIRE_MAX];

static uint32_t tp_time(void)
{
    return tp_time_us;
}

static uint32_t tp_clock(void)
{
    tp_clock_ns += tp_clock_step_ns;
    return tp_clock_ns;
}

static size_t tp_pc_read(uint8_t *buf, size_t max)
{
    return host_ring_get(&tp_rx, buf, max);
}

static size_t tp_pc_write(const uint8_t *buf, size_t n)
{
    return host_ring_put(&tp_tx, buf, n);
}

static size_t tp_pc_tx_space(void)
{
    size_t space = host_ring_space(&tp_tx);
    return space < tp_tx_limit ? space : tp_tx_limit;
}

static unsigned tp_bus_count(void)
{
    return 0;
}

static size_t tp_bus_write(unsigned bus, const uint8_t *buf, size_t n)
{
    (void)bus;
    (void)buf;
    (void)n;
    return 0;
}

static size_t tp_bus_read(unsigned bus, uint8_t *buf, size_t max)
{
    (void)bus;
    (void)buf;
    (void)max;
    return 0;
}

static int tp_bus_busy(unsigned bus)
{
    (void)bus;
    return 0;
}

static uint16_t tp_adc_read(unsigned channel)
{
    (void)channel;
    return 0;
}

static int tp_storage_read(uint32_t offset, uint8_t *buf, size_t len)
{
    if (tp_storage_fail || offset > TP_STORAGE_SIZE || len > TP_STORAGE_SIZE - offset) {
        return -1;
    }
    memcpy(buf, &tp_storage[offset], len);
    return 0;
}

static int tp_storage_write(uint32_t offset, const uint8_t *buf, size_t len)
{
    if (tp_storage_fail || offset > TP_STORAGE_SIZE || len > TP_STORAGE_SIZE - offset) {
        return -1;
    }
    memcpy(&tp_storage[offset], buf, len);
    tp_storage_writes++;
    return 0;
}

static void tp_irq_lock(void)
{
    tp_lock_depth++;
    tp_locks_taken++;
}

static void tp_irq_unlock(void)
{
    assert_true(tp_lock_depth > 0);
    tp_lock_depth--;
}

static size_t tp_build_id(uint8_t *out, size_t max)
{
    static const uint8_t id[4] = {0xDE, 0xAD, 0xBE, 0xEF};
    if (max < sizeof id) {
        return 0;
    }
    memcpy(out, id, sizeof id);
    return sizeof id;
}

static size_t tp_mem_regions(fw_mem_region_t *out, size_t max)
{
    size_t n = tp_region_count < max ? tp_region_count : max;
    memcpy(out, tp_regions, n * sizeof *out);
    return n;
}

/* A poisoned hole inside a region, as a sanitiser's redzone would be: bytes never touched. */
static int tp_mem_accessible(uintptr_t addr, size_t len)
{
    return tp_hole_length == 0 || addr >= tp_hole_start + tp_hole_length ||
           (addr < tp_hole_start && tp_hole_start - addr >= len);
}

static const fw_platform_t platform = {
    tp_time,         tp_clock,         tp_pc_read,  tp_pc_write,   tp_pc_tx_space,
    tp_storage_read, tp_storage_write, tp_irq_lock, tp_irq_unlock, tp_build_id,
    tp_mem_regions,  tp_mem_accessible,
};

/* No servos, a silent ADC: the humanoid's devices the core's tests never use. */
static const fw_devices_t devices = {
    tp_bus_count, tp_bus_write, tp_bus_read, tp_bus_busy, tp_adc_read,
};

static void set_region(size_t i, void *start, size_t len, uint8_t flags, const char *name)
{
    tp_regions[i].start = (uintptr_t)start;
    tp_regions[i].length = len;
    tp_regions[i].flags = flags;
    strncpy(tp_regions[i].name, name, sizeof tp_regions[i].name - 1u);
    tp_regions[i].name[sizeof tp_regions[i].name - 1u] = '\0';
}

void tp_reset(void)
{
    tp_time_us = 0;
    tp_clock_ns = 0;
    tp_clock_step_ns = 0;
    memset(tp_storage, 0xFF, sizeof tp_storage);
    tp_storage_fail = 0;
    tp_storage_writes = 0;
    tp_lock_depth = 0;
    tp_locks_taken = 0;
    tp_tx_limit = TP_TX_SIZE;
    memset(tp_regions, 0, sizeof tp_regions);
    memset(&tp_mem, 0, sizeof tp_mem);
    set_region(0, tp_ram, sizeof tp_ram, FW_MEM_READABLE | FW_MEM_WRITABLE, "ram");
    set_region(1, tp_rom, sizeof tp_rom, FW_MEM_READABLE, "rom");
    tp_region_count = 2;
    tp_hole_start = 0;
    tp_hole_length = 0;
    host_ring_init(&tp_rx, rx_storage, sizeof rx_storage);
    host_ring_init(&tp_tx, tx_storage, sizeof tx_storage);
    frame_decoder_init(&reply_decoder);
}

const fw_platform_t *tp_platform(void)
{
    return &platform;
}

const fw_devices_t *tp_devices(void)
{
    return &devices;
}

void tp_send(uint8_t cmd, uint8_t seq, const uint8_t *data, size_t len)
{
    size_t n = frame_encode(cmd, seq, data, len, wire, sizeof wire);
    assert_true(n > 0);
    assert_int_equal(host_ring_put(&tp_rx, wire, n), n);
}

void tp_send_raw(const uint8_t *bytes, size_t len)
{
    assert_int_equal(host_ring_put(&tp_rx, bytes, len), len);
}

int tp_recv(tp_frame_t *out)
{
    uint8_t byte;
    frame_t f;
    while (host_ring_get(&tp_tx, &byte, 1) == 1) {
        frame_result_t r = frame_decode_byte(&reply_decoder, byte, &f);
        /* The firmware must only ever send well-formed frames. */
        assert_true(r == FRAME_NONE || r == FRAME_OK);
        if (r == FRAME_OK) {
            out->cmd = f.cmd;
            out->seq = f.seq;
            out->dlen = f.dlen;
            memcpy(out->data, f.data, f.dlen);
            return 1;
        }
    }
    return 0;
}

int tp_recv_cmd(uint8_t cmd, tp_frame_t *out)
{
    while (tp_recv(out)) {
        if (out->cmd == cmd) {
            return 1;
        }
    }
    return 0;
}

void tp_drain(void)
{
    tp_frame_t f;
    while (tp_recv(&f)) {
    }
}

void tp_start_firmware(void)
{
    tp_reset();
    assert_int_equal(fw_init(&platform, &devices), 0);
    fw_start();
    fw_poll();
    tp_drain();
}

void tp_request(uint8_t cmd, uint8_t seq, const uint8_t *data, size_t len, tp_frame_t *reply)
{
    uint8_t expected = (cmd >= 1u && cmd <= 0x5Fu) ? (uint8_t)(cmd | 0x80u) : 0xFFu;
    tp_send(cmd, seq, data, len);
    fw_poll();
    assert_true(tp_recv_cmd(expected, reply));
    assert_true(reply->dlen >= 2u);
    assert_int_equal(reply->data[0], seq);
}

void tp_cycle(void)
{
    sched_timer_tick();
    fw_poll();
}
