/*
 * test_proto.c - the protocol dispatcher end to end in C: request frames go into the fake
 * UART, fw_poll() runs, reply frames come out and are decoded and checked field by field.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "agent.h"
#include "fw_main.h"
#include "mem.h"
#include "param.h"
#include "proto.h"
#include "sched.h"
#include "status.h"
#include "test_platform.h"
#include "wire.h"

#define A sizeof(void *)

static tp_frame_t reply;

static int setup(void **state)
{
    (void)state;
    tp_start_firmware();
    return 0;
}

static size_t put_addr(uint8_t *out, const void *p)
{
    wire_put_uint(out, (uint64_t)(uintptr_t)p, A);
    return A;
}

static uint8_t status_of(const tp_frame_t *f)
{
    return f->data[1];
}

static uint32_t status_field(const tp_frame_t *f, unsigned index)
{
    return wire_get_u32(&f->data[2 + 4 * index]);
}

static uint16_t find_param(const char *name)
{
    uint16_t id = param_find(name);
    assert_int_not_equal(id, PARAM_NO_ID);
    return id;
}

static void test_start_logs_firmware_started(void **state)
{
    (void)state;
    tp_reset();
    assert_int_equal(fw_init(tp_platform(), tp_devices()), 0);
    fw_start();
    assert_true(tp_recv(&reply));
    assert_int_equal(reply.cmd, PROTO_MSG_LOG);
    assert_int_equal(reply.seq, 0);
    assert_int_equal(reply.data[0], 1); /* info */
    assert_int_equal(wire_get_u32(&reply.data[1]), 0);
    assert_true(reply.dlen > 5 + 16);
    assert_memory_equal(&reply.data[5], "firmware started", 16);
}

static void test_hello(void **state)
{
    const uint8_t *p;
    size_t pos;
    (void)state;
    tp_request(PROTO_CMD_HELLO, 0, NULL, 0, &reply);
    assert_int_equal(reply.cmd, 0x81);
    assert_int_equal(status_of(&reply), 0);
    p = &reply.data[2];
    assert_int_equal(wire_get_u16(&p[0]), 1);
    assert_int_equal(wire_get_u16(&p[2]), FW_MAX_PAYLOAD);
    {
        const uint16_t probe = 1;
        assert_int_equal(p[4], *(const uint8_t *)&probe == 1 ? 0 : 1);
    }
    assert_int_equal(p[5], A);
    assert_int_equal(wire_get_u32(&p[6]), 10000);
    assert_int_equal(wire_get_u32(&p[10]), 0x7F); /* 0x40: streaming */
    assert_true(wire_get_uint(&p[14], 8) == (uint64_t)(uintptr_t)&fw_identity);
    pos = 22;
    assert_int_equal(p[pos], 4);
    assert_memory_equal(&p[pos + 1], "\xDE\xAD\xBE\xEF", 4);
    pos += 5;
    assert_int_equal(p[pos], 13);
    assert_memory_equal(&p[pos + 1], "humanoid-core", 13);
    pos += 14;
    assert_int_equal(p[pos], 5);
    assert_memory_equal(&p[pos + 1], "0.1.0", 5);
    pos += 6;
    assert_int_equal(p[pos], 11);
    assert_memory_equal(&p[pos + 1], "fw_identity", 11);
    pos += 12;
    assert_int_equal(reply.dlen, 2 + pos);

    tp_request(PROTO_CMD_HELLO, 1, (const uint8_t *)"x", 1, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_LENGTH);
    assert_int_equal(reply.dlen, 2);
}

static void test_read_mem(void **state)
{
    uint8_t req[16];
    size_t n;
    (void)state;
    memcpy(tp_ram + 40, "\x01\x02\x03\x04\x05", 5);
    n = put_addr(req, tp_ram + 40);
    wire_put_u16(&req[n], 5);
    tp_request(PROTO_CMD_READ_MEM, 1, req, n + 2, &reply);
    assert_int_equal(reply.cmd, 0x82);
    assert_int_equal(status_of(&reply), FW_OK);
    assert_int_equal(reply.dlen, 7);
    assert_memory_equal(&reply.data[2], "\x01\x02\x03\x04\x05", 5);

    n = put_addr(req, tp_ram + TP_RAM_SIZE - 2); /* straddles the end */
    wire_put_u16(&req[n], 4);
    tp_request(PROTO_CMD_READ_MEM, 2, req, n + 2, &reply);
    assert_int_equal(status_of(&reply), FW_E_OUT_OF_RANGE);
    assert_int_equal(reply.dlen, 2);

    n = put_addr(req, tp_ram);
    wire_put_u16(&req[n], FW_MAX_PAYLOAD - 1); /* + 2 header bytes > max_payload */
    tp_request(PROTO_CMD_READ_MEM, 3, req, n + 2, &reply);
    assert_int_equal(status_of(&reply), FW_E_TOO_LARGE);

    wire_put_u16(&req[n], 0);
    tp_request(PROTO_CMD_READ_MEM, 4, req, n + 2, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_LENGTH);

    tp_request(PROTO_CMD_READ_MEM, 5, req, n + 1, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_LENGTH);
}

static void test_read_largest_block(void **state)
{
    static uint8_t big[FW_MAX_PAYLOAD];
    uint8_t req[16];
    size_t n, i;
    (void)state;
    for (i = 0; i < sizeof big; i++) {
        big[i] = (uint8_t)(i ^ 0x7E);
    }
    tp_regions[2].start = (uintptr_t)big;
    tp_regions[2].length = sizeof big;
    tp_regions[2].flags = FW_MEM_READABLE;
    tp_region_count = 3;
    assert_int_equal(fw_init(tp_platform(), tp_devices()), 0);
    fw_start();
    tp_drain();
    n = put_addr(req, big);
    wire_put_u16(&req[n], FW_MAX_PAYLOAD - 2);
    tp_request(PROTO_CMD_READ_MEM, 9, req, n + 2, &reply);
    assert_int_equal(status_of(&reply), FW_OK);
    assert_int_equal(reply.dlen, FW_MAX_PAYLOAD);
    assert_memory_equal(&reply.data[2], big, FW_MAX_PAYLOAD - 2);
}

static void test_write_mem(void **state)
{
    uint8_t req[32];
    size_t n;
    (void)state;
    n = put_addr(req, tp_ram + 7);
    memcpy(&req[n], "hello", 5);
    tp_request(PROTO_CMD_WRITE_MEM, 1, req, n + 5, &reply);
    assert_int_equal(reply.cmd, 0x83);
    assert_int_equal(status_of(&reply), FW_OK);
    assert_int_equal(reply.dlen, 2);
    assert_memory_equal(tp_ram + 7, "hello", 5);

    n = put_addr(req, tp_rom + 1);
    memcpy(&req[n], "nope", 4);
    tp_request(PROTO_CMD_WRITE_MEM, 2, req, n + 4, &reply);
    assert_int_equal(status_of(&reply), FW_E_READ_ONLY);
    assert_int_equal(tp_rom[1], 0);

    n = put_addr(req, tp_ram + TP_RAM_SIZE - 2);
    memcpy(&req[n], "nope", 4);
    tp_request(PROTO_CMD_WRITE_MEM, 3, req, n + 4, &reply);
    assert_int_equal(status_of(&reply), FW_E_OUT_OF_RANGE);
    assert_int_equal(tp_ram[TP_RAM_SIZE - 2], 0);

    tp_request(PROTO_CMD_WRITE_MEM, 4, req, n, &reply); /* no data byte */
    assert_int_equal(status_of(&reply), FW_E_BAD_LENGTH);
}

extern const uint8_t __start_fw_protected[];
extern const uint8_t __stop_fw_protected[];
extern const fw_platform_t *fw_platform_in_use;

/* The protocol's own state refuses PC writes even when a region offers it as writable RAM. */
static void test_protected_state_refuses_writes(void **state)
{
    const fw_mem_region_t *table;
    fw_mem_region_t before;
    uint8_t req[32];
    uint8_t got[sizeof before];
    size_t n;
    uint32_t tx_frames;
    const fw_platform_t *platform = fw_platform();
    (void)state;
    /* A platform (a Cortex-M's single RAM region) may well cover the section: here it does. */
    tp_regions[2].start = (uintptr_t)__start_fw_protected;
    tp_regions[2].length = (uintptr_t)(__stop_fw_protected - __start_fw_protected);
    tp_regions[2].flags = FW_MEM_READABLE | FW_MEM_WRITABLE;
    strcpy(tp_regions[2].name, "all");
    tp_region_count = 3;
    assert_int_equal(mem_init(), 3);
    table = mem_region(0);
    assert_true(mem_protected((uintptr_t)table, 1));
    assert_true(mem_protected((uintptr_t)&proto_link, sizeof proto_link));
    memcpy(&before, table, sizeof before);

    /* Lifting the bounds check: make region 0 cover everything. */
    n = put_addr(req, table);
    memset(&req[n], 0xFF, 2u * sizeof(uintptr_t));
    tp_request(PROTO_CMD_WRITE_MEM, 1, req, n + 2u * sizeof(uintptr_t), &reply);
    assert_int_equal(status_of(&reply), FW_E_READ_ONLY);
    assert_memory_equal(table, &before, sizeof before);

    /* The platform pointer (0x10 there sent the POSIX firmware to a wild address). */
    n = put_addr(req, (const uint8_t *)&fw_platform_in_use);
    memset(&req[n], 0x10, sizeof(void *));
    tp_request(PROTO_CMD_WRITE_MEM, 2, req, n + sizeof(void *), &reply);
    assert_int_equal(status_of(&reply), FW_E_READ_ONLY);
    assert_ptr_equal(fw_platform(), platform);

    /* A masked write into the link counters. */
    tx_frames = proto_link.tx_frames;
    n = put_addr(req, &proto_link.tx_frames);
    req[n] = 4;
    memset(&req[n + 1], 0, 4);    /* value */
    memset(&req[n + 5], 0xFF, 4); /* mask */
    tp_request(PROTO_CMD_MASKED_WRITE, 3, req, n + 9, &reply);
    assert_int_equal(status_of(&reply), FW_E_READ_ONLY);
    assert_int_equal(reply.dlen, 2);
    assert_true(proto_link.tx_frames > tx_frames); /* counted on, never zeroed */

    /* Reads stay allowed, and the rest of the writable RAM stays writable. */
    n = put_addr(req, table);
    wire_put_u16(&req[n], sizeof got);
    tp_request(PROTO_CMD_READ_MEM, 4, req, n + 2, &reply);
    assert_int_equal(status_of(&reply), FW_OK);
    memcpy(got, &reply.data[2], sizeof got);
    assert_memory_equal(got, &before, sizeof got);
    n = put_addr(req, tp_ram);
    req[n] = 0x5A;
    tp_request(PROTO_CMD_WRITE_MEM, 5, req, n + 1, &reply);
    assert_int_equal(status_of(&reply), FW_OK);
    assert_int_equal(tp_ram[0], 0x5A);
}

static void test_read_many(void **state)
{
    uint8_t req[64];
    size_t pos = 1;
    (void)state;
    memcpy(tp_ram, "ABCDEFGH", 8);
    tp_rom[5] = 0x99;
    req[0] = 3;
    pos += put_addr(&req[pos], tp_ram + 4);
    wire_put_u16(&req[pos], 2);
    pos += 2;
    pos += put_addr(&req[pos], tp_rom + 5);
    wire_put_u16(&req[pos], 1);
    pos += 2;
    pos += put_addr(&req[pos], tp_ram);
    wire_put_u16(&req[pos], 3);
    pos += 2;
    tp_request(PROTO_CMD_READ_MANY, 1, req, pos, &reply);
    assert_int_equal(reply.cmd, 0x84);
    assert_int_equal(status_of(&reply), FW_OK);
    assert_int_equal(reply.dlen, 2 + 6);
    assert_memory_equal(&reply.data[2], "EF\x99" "ABC", 6);

    /* The second range straddles the end of rom: OUT_OF_RANGE with its index. */
    put_addr(&req[1 + A + 2], tp_rom + TP_ROM_SIZE - 1);
    wire_put_u16(&req[1 + 2 * A + 2], 2);
    tp_request(PROTO_CMD_READ_MANY, 2, req, pos, &reply);
    assert_int_equal(status_of(&reply), FW_E_OUT_OF_RANGE);
    assert_int_equal(reply.dlen, 3);
    assert_int_equal(reply.data[2], 1);

    tp_request(PROTO_CMD_READ_MANY, 3, req, pos - 1, &reply); /* count disagrees with length */
    assert_int_equal(status_of(&reply), FW_E_BAD_LENGTH);
    req[0] = 0;
    tp_request(PROTO_CMD_READ_MANY, 4, req, 1, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_LENGTH);

    /* Four full RAM reads: each in range, together too large. */
    req[0] = 4;
    for (pos = 0; pos < 4; pos++) {
        put_addr(&req[1 + pos * (A + 2)], tp_ram);
        wire_put_u16(&req[1 + pos * (A + 2) + A], TP_RAM_SIZE);
    }
    tp_request(PROTO_CMD_READ_MANY, 5, req, 1 + 4 * (A + 2), &reply);
    assert_int_equal(status_of(&reply), FW_E_TOO_LARGE);
}

static void test_masked_write_on_flag_bitfield(void **state)
{
    fw_flags_t bits;
    uint8_t req[64];
    size_t n, w = sizeof(fw_flags_t);
    unsigned locks;
    (void)state;
    assert_true(w <= 8);
    tp_regions[2].start = (uintptr_t)&fw_flags;
    tp_regions[2].length = sizeof fw_flags;
    tp_regions[2].flags = FW_MEM_READABLE | FW_MEM_WRITABLE;
    tp_region_count = 3;
    assert_int_equal(fw_init(tp_platform(), tp_devices()), 0);
    fw_start();
    tp_drain();
    fw_flags.estop = 1;
    fw_flags.mode = 5;

    /* Value and mask from the bitfield's own layout, as the host computes them from DWARF. */
    memset(&bits, 0, sizeof bits);
    bits.torque_on = 1;
    n = put_addr(req, (const void *)&fw_flags);
    req[n++] = (uint8_t)w;
    memcpy(&req[n], &bits, w); /* value */
    memcpy(&req[n + w], &bits, w); /* mask */
    locks = tp_locks_taken;
    tp_request(PROTO_CMD_MASKED_WRITE, 1, req, n + 2 * w, &reply);
    assert_int_equal(reply.cmd, 0x85);
    assert_int_equal(status_of(&reply), FW_OK);
    assert_int_equal(reply.dlen, 2 + w);
    assert_true(tp_locks_taken > locks);
    assert_int_equal(fw_flags.torque_on, 1);
    assert_int_equal(fw_flags.estop, 1);
    assert_int_equal(fw_flags.mode, 5);
    assert_memory_equal(&reply.data[2], (const void *)&fw_flags, w);

    /* Clear mode only: value 0 under the mode mask. */
    memset(&bits, 0, sizeof bits);
    bits.mode = 7;
    memset(&req[n], 0, w);
    memcpy(&req[n + w], &bits, w);
    tp_request(PROTO_CMD_MASKED_WRITE, 2, req, n + 2 * w, &reply);
    assert_int_equal(status_of(&reply), FW_OK);
    assert_int_equal(fw_flags.mode, 0);
    assert_int_equal(fw_flags.torque_on, 1);
    assert_int_equal(fw_flags.estop, 1);

    req[n - 1] = 9; /* width 9 */
    tp_request(PROTO_CMD_MASKED_WRITE, 3, req, A + 1 + 18, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_VALUE);
    req[n - 1] = (uint8_t)w;
    tp_request(PROTO_CMD_MASKED_WRITE, 4, req, n + 2 * w - 1, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_LENGTH);

    n = put_addr(req, tp_rom);
    req[n++] = 1;
    req[n++] = 0xFF;
    req[n++] = 0xFF;
    tp_request(PROTO_CMD_MASKED_WRITE, 5, req, n, &reply);
    assert_int_equal(status_of(&reply), FW_E_READ_ONLY);
    assert_int_equal(tp_rom[0], 0);
}

static void test_mem_regions(void **state)
{
    const uint8_t *p;
    (void)state;
    tp_request(PROTO_CMD_MEM_REGIONS, 1, NULL, 0, &reply);
    assert_int_equal(reply.cmd, 0x87);
    assert_int_equal(status_of(&reply), FW_OK);
    p = &reply.data[2];
    assert_int_equal(p[0], 2);
    assert_true(wire_get_uint(&p[1], A) == (uint64_t)(uintptr_t)tp_ram);
    assert_true(wire_get_uint(&p[1 + A], A) == TP_RAM_SIZE);
    assert_int_equal(p[1 + 2 * A], 3);
    assert_int_equal(p[2 + 2 * A], 3);
    assert_memory_equal(&p[3 + 2 * A], "ram", 3);
    p += 1 + 2 * A + 1 + 4;
    assert_true(wire_get_uint(p, A) == (uint64_t)(uintptr_t)tp_rom);
    assert_int_equal(p[2 * A], 1);
    assert_memory_equal(&p[2 * A + 2], "rom", 3);
    assert_int_equal(reply.dlen, 2 + 1 + 2 * (2 * A + 5));
}

static void test_params_over_the_link(void **state)
{
    uint8_t req[8];
    uint16_t id = find_param("core.status_period_ms");
    uint16_t ro = find_param("core.cycle_period_us");
    const uint8_t *p;
    (void)state;
    tp_request(PROTO_CMD_PARAM_COUNT, 1, NULL, 0, &reply);
    assert_int_equal(reply.cmd, 0x90);
    assert_int_equal(wire_get_u16(&reply.data[2]), param_count());
    assert_true(param_count() >= 5);

    wire_put_u16(req, id);
    tp_request(PROTO_CMD_PARAM_INFO, 2, req, 2, &reply);
    assert_int_equal(status_of(&reply), FW_OK);
    p = &reply.data[2];
    assert_int_equal(wire_get_u16(p), id);
    assert_int_equal(p[2], PARAM_U16);
    assert_int_equal(p[3], PARAM_FLAG_PERSISTENT);
    assert_int_equal(wire_get_u16(&p[4]), 500);  /* value */
    assert_int_equal(wire_get_u16(&p[6]), 0);    /* min */
    assert_int_equal(wire_get_u16(&p[8]), 60000); /* max */
    assert_int_equal(wire_get_u16(&p[10]), 500); /* default */
    assert_int_equal(p[12], 21);
    assert_memory_equal(&p[13], "core.status_period_ms", 21);
    assert_int_equal(p[34], 2);
    assert_memory_equal(&p[35], "ms", 2);
    assert_int_equal(p[37], strlen(param_def(id)->description));
    assert_int_equal(reply.dlen, 2 + 38 + p[37]);

    wire_put_u16(&req[2], 1230);
    tp_request(PROTO_CMD_PARAM_SET, 3, req, 4, &reply);
    assert_int_equal(reply.cmd, 0x93);
    assert_int_equal(status_of(&reply), FW_OK);
    assert_int_equal(wire_get_u16(&reply.data[2]), id);
    assert_int_equal(reply.data[4], PARAM_U16);
    assert_int_equal(wire_get_u16(&reply.data[5]), 1230);
    assert_int_equal(status_period_ms, 1230);

    tp_request(PROTO_CMD_PARAM_GET, 4, req, 2, &reply);
    assert_int_equal(wire_get_u16(&reply.data[5]), 1230);
    assert_int_equal(reply.dlen, 7);

    wire_put_u16(&req[2], 60001);
    tp_request(PROTO_CMD_PARAM_SET, 5, req, 4, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_VALUE);
    assert_int_equal(reply.dlen, 2);
    assert_int_equal(status_period_ms, 1230);

    tp_request(PROTO_CMD_PARAM_SET, 6, req, 3, &reply); /* value too short for a u16 */
    assert_int_equal(status_of(&reply), FW_E_BAD_LENGTH);

    wire_put_u16(req, ro);
    wire_put_u32(&req[2], 5);
    tp_request(PROTO_CMD_PARAM_SET, 7, req, 6, &reply);
    assert_int_equal(status_of(&reply), FW_E_READ_ONLY);

    wire_put_u16(req, param_count());
    tp_request(PROTO_CMD_PARAM_GET, 8, req, 2, &reply);
    assert_int_equal(status_of(&reply), FW_E_UNKNOWN_PARAM);
    tp_request(PROTO_CMD_PARAM_INFO, 9, req, 2, &reply);
    assert_int_equal(status_of(&reply), FW_E_UNKNOWN_PARAM);
    tp_request(PROTO_CMD_PARAM_GET, 10, req, 1, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_LENGTH);
}

static void test_param_change_logged_at_debug(void **state)
{
    uint8_t req[4];
    uint8_t level = 0;
    (void)state;
    tp_request(PROTO_CMD_SET_LOG_LEVEL, 1, &level, 1, &reply);
    assert_int_equal(status_of(&reply), FW_OK);
    wire_put_u16(req, find_param("core.led_blink_ms"));
    wire_put_u16(&req[2], 250);
    tp_send(PROTO_CMD_PARAM_SET, 2, req, 4);
    fw_poll();
    assert_true(tp_recv(&reply));
    assert_int_equal(reply.cmd, 0x93); /* the reply comes first */
    assert_true(tp_recv(&reply));
    assert_int_equal(reply.cmd, PROTO_MSG_LOG);
    assert_int_equal(reply.data[0], 0);
    assert_memory_equal(&reply.data[5], "param core.led_blink_ms changed", 31);
}

static void test_param_storage_commands(void **state)
{
    uint8_t req[4];
    uint16_t id = find_param("core.led_blink_ms");
    (void)state;
    tp_request(PROTO_CMD_PARAM_LOAD, 1, NULL, 0, &reply);
    assert_int_equal(status_of(&reply), FW_E_STORAGE_ERROR); /* erased storage */

    wire_put_u16(req, id);
    wire_put_u16(&req[2], 777);
    tp_request(PROTO_CMD_PARAM_SET, 2, req, 4, &reply);
    tp_request(PROTO_CMD_PARAM_SAVE, 3, NULL, 0, &reply);
    assert_int_equal(reply.cmd, 0x94);
    assert_int_equal(status_of(&reply), FW_OK);
    tp_request(PROTO_CMD_PARAM_DEFAULTS, 4, NULL, 0, &reply);
    assert_int_equal(reply.cmd, 0x96);
    tp_request(PROTO_CMD_PARAM_GET, 5, req, 2, &reply);
    assert_int_equal(wire_get_u16(&reply.data[5]), 500);
    tp_request(PROTO_CMD_PARAM_LOAD, 6, NULL, 0, &reply);
    assert_int_equal(reply.cmd, 0x95);
    assert_int_equal(status_of(&reply), FW_OK);
    tp_request(PROTO_CMD_PARAM_GET, 7, req, 2, &reply);
    assert_int_equal(wire_get_u16(&reply.data[5]), 777);

    /* A restart loads the saved image by itself. */
    assert_int_equal(fw_init(tp_platform(), tp_devices()), 0);
    fw_start();
    tp_drain();
    tp_request(PROTO_CMD_PARAM_GET, 8, req, 2, &reply);
    assert_int_equal(wire_get_u16(&reply.data[5]), 777);

    tp_storage_fail = 1;
    tp_request(PROTO_CMD_PARAM_SAVE, 9, NULL, 0, &reply);
    assert_int_equal(status_of(&reply), FW_E_STORAGE_ERROR);
    tp_request(PROTO_CMD_PARAM_SAVE, 10, (const uint8_t *)"x", 1, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_LENGTH);
}

static void test_log_level_filters(void **state)
{
    uint8_t level = 5;
    (void)state;
    tp_request(PROTO_CMD_SET_LOG_LEVEL, 1, &level, 1, &reply);
    assert_int_equal(reply.cmd, 0xA0);
    assert_int_equal(status_of(&reply), FW_E_BAD_VALUE);

    /* Two ticks without a poll in between: an overrun, warned about in the next cycle. */
    level = 3;
    tp_request(PROTO_CMD_SET_LOG_LEVEL, 2, &level, 1, &reply);
    assert_int_equal(status_of(&reply), FW_OK);
    sched_timer_tick();
    tp_cycle();
    assert_int_equal(sched_stats.overruns, 1);
    assert_false(tp_recv_cmd(PROTO_MSG_LOG, &reply));

    level = 2;
    tp_request(PROTO_CMD_SET_LOG_LEVEL, 3, &level, 1, &reply);
    sched_timer_tick();
    tp_cycle();
    assert_true(tp_recv_cmd(PROTO_MSG_LOG, &reply));
    assert_int_equal(reply.data[0], 2);
    assert_int_equal(wire_get_u32(&reply.data[1]), sched_stats.cycle_counter);
    assert_memory_equal(&reply.data[5], "1 timer overrun(s), 2 in total", 30);
}

static unsigned count_status_messages(unsigned cycles)
{
    unsigned i, n = 0;
    for (i = 0; i < cycles; i++) {
        tp_cycle();
    }
    while (tp_recv_cmd(PROTO_MSG_STATUS, &reply)) {
        n++;
    }
    return n;
}

static void test_status_period(void **state)
{
    uint8_t req[2];
    (void)state;
    assert_int_equal(count_status_messages(100), 2); /* default 500 ms */

    wire_put_u16(req, 15);
    tp_request(PROTO_CMD_SET_STATUS_PERIOD, 1, req, 2, &reply);
    assert_int_equal(reply.cmd, 0xA1);
    assert_int_equal(status_of(&reply), FW_OK);
    assert_int_equal(wire_get_u16(&reply.data[2]), 20); /* rounded up to whole cycles */
    assert_int_equal(count_status_messages(10), 5);
    /* The unsolicited message is the bare record, without REQSEQ and STATUS. */
    assert_int_equal(reply.cmd, PROTO_MSG_STATUS);
    assert_int_equal(reply.dlen, STATUS_RECORD_SIZE);
    assert_int_equal(wire_get_u32(&reply.data[0]), sched_stats.cycle_counter);

    wire_put_u16(req, 0);
    tp_request(PROTO_CMD_SET_STATUS_PERIOD, 2, req, 2, &reply);
    assert_int_equal(wire_get_u16(&reply.data[2]), 0);
    assert_int_equal(count_status_messages(200), 0);

    wire_put_u16(req, 60001);
    tp_request(PROTO_CMD_SET_STATUS_PERIOD, 3, req, 2, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_VALUE);
    wire_put_u16(req, 65535);
    tp_request(PROTO_CMD_SET_STATUS_PERIOD, 4, req, 2, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_VALUE);
    tp_request(PROTO_CMD_SET_STATUS_PERIOD, 5, req, 1, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_LENGTH);
}

static void test_status_get_counts(void **state)
{
    (void)state;
    tp_clock_step_ns = 1000;
    tp_cycle();
    tp_cycle();
    tp_time_us = 12345;
    tp_request(PROTO_CMD_STATUS_GET, 0, NULL, 0, &reply);
    assert_int_equal(reply.cmd, 0x86);
    assert_int_equal(reply.dlen, 2 + 48);
    assert_int_equal(status_field(&reply, 0), 2);     /* cycles */
    assert_int_equal(status_field(&reply, 1), 1000);  /* last_cycle_ns */
    assert_int_equal(status_field(&reply, 2), 1000);  /* max_cycle_ns */
    assert_int_equal(status_field(&reply, 3), 0);     /* overruns */
    assert_int_equal(status_field(&reply, 4), 0);     /* active module */
    assert_int_equal(status_field(&reply, 5), 1);     /* rx frames: this request */
    assert_int_equal(status_field(&reply, 6), 1);     /* tx frames: the start-up log */
    assert_int_equal(status_field(&reply, 11), 12);   /* uptime ms */
    tp_request(PROTO_CMD_STATUS_GET, 1, NULL, 0, &reply);
    assert_int_equal(status_field(&reply, 5), 2);
    assert_int_equal(status_field(&reply, 6), 2);
}

static void test_unknown_commands(void **state)
{
    (void)state;
    tp_request(0x08, 1, NULL, 0, &reply);
    assert_int_equal(reply.cmd, 0x88);
    assert_int_equal(status_of(&reply), FW_E_UNKNOWN_COMMAND);
    assert_int_equal(reply.dlen, 2);
    tp_request(0x3F, 2, NULL, 0, &reply); /* streaming range, not assigned */
    assert_int_equal(reply.cmd, 0xBF);
    assert_int_equal(status_of(&reply), FW_E_UNKNOWN_COMMAND);
    tp_request(0x5F, 3, (const uint8_t *)"abc", 3, &reply);
    assert_int_equal(reply.cmd, 0xDF);
    assert_int_equal(status_of(&reply), FW_E_UNKNOWN_COMMAND);

    tp_request(0x60, 4, NULL, 0, &reply);
    assert_int_equal(reply.cmd, 0xFF);
    assert_int_equal(status_of(&reply), FW_E_UNKNOWN_COMMAND);
    assert_int_equal(reply.dlen, 3);
    assert_int_equal(reply.data[2], 0x60);
    tp_request(0x00, 5, NULL, 0, &reply);
    assert_int_equal(reply.cmd, 0xFF);
    assert_int_equal(reply.data[2], 0x00);
    tp_request(0x81, 6, NULL, 0, &reply);
    assert_int_equal(reply.cmd, 0xFF);
    assert_int_equal(reply.data[2], 0x81);
}

static unsigned echo_after_calls;
static uint16_t echo_after_arg;

static void echo_after(uint16_t arg)
{
    echo_after_calls++;
    echo_after_arg = arg;
}

/* Echoes its DATA; "!" fails with a payload the dispatcher must drop, "?" keeps it. */
static void h_echo(const frame_t *req, proto_reply_t *r)
{
    memcpy(r->payload, req->data, req->dlen);
    r->len = req->dlen;
    r->after_reply = echo_after;
    r->after_arg = req->cmd;
    if (req->dlen == 1 && (req->data[0] == '!' || req->data[0] == '?')) {
        r->status = FW_E_BAD_VALUE;
        r->payload_on_error = req->data[0] == '?';
    }
}

static void h_too_long(const frame_t *req, proto_reply_t *r)
{
    (void)req;
    r->len = PROTO_REPLY_PAYLOAD_MAX + 1u; /* a buggy handler: nothing past the buffer is sent */
}

static void test_command_tables(void **state)
{
    static const proto_command_t echo[] = {
        {0x50, 0x51, 0x100u, h_echo},
        {0x52, 0x52, 0, h_too_long},
    };
    static const proto_command_t hello[] = {{PROTO_CMD_HELLO, PROTO_CMD_HELLO, 0, h_echo}};
    static const proto_command_t clash[] = {{0x08, 0x08, 0, h_echo}, {0x51, 0x58, 0, h_echo}};
    static const proto_command_t self_clash[] = {{0x08, 0x09, 0, h_echo}, {0x09, 0x09, 0, h_echo}};
    static const proto_command_t beyond[] = {{0x5F, 0x60, 0, h_echo}};
    static const proto_command_t reversed[] = {{0x09, 0x08, 0, h_echo}};
    static const proto_command_t no_handler[] = {{0x08, 0x08, 0, NULL}};
    static const proto_command_t streams[] = {{0x3F, 0x3F, 0, h_echo}};
    (void)state;
    assert_int_equal(PROTO_REGISTER_COMMANDS(hello), -1);      /* HELLO is the protocol's */
    assert_int_equal(PROTO_REGISTER_COMMANDS(self_clash), -1);
    assert_int_equal(PROTO_REGISTER_COMMANDS(beyond), -1);
    assert_int_equal(PROTO_REGISTER_COMMANDS(reversed), -1);
    assert_int_equal(PROTO_REGISTER_COMMANDS(no_handler), -1);
    assert_int_equal(proto_register_commands(echo, 0), -1);
    assert_int_equal(PROTO_REGISTER_COMMANDS(echo), 0);
    assert_int_equal(PROTO_REGISTER_COMMANDS(clash), -1);     /* 0x51 is taken: all refused */
    tp_request(0x08, 1, NULL, 0, &reply);
    assert_int_equal(status_of(&reply), FW_E_UNKNOWN_COMMAND);
    assert_int_equal(PROTO_REGISTER_COMMANDS(streams), 0);    /* a free number in a range */

    tp_request(PROTO_CMD_HELLO, 2, NULL, 0, &reply);
    assert_int_equal(wire_get_u32(&reply.data[2 + 10]), 0x17F); /* the new entry's bit too */

    echo_after_calls = 0;
    tp_request(0x51, 3, (const uint8_t *)"abc", 3, &reply);
    assert_int_equal(reply.cmd, 0xD1);
    assert_int_equal(status_of(&reply), FW_OK);
    assert_int_equal(reply.dlen, 5);
    assert_memory_equal(&reply.data[2], "abc", 3);
    assert_int_equal(echo_after_calls, 1);
    assert_int_equal(echo_after_arg, 0x51);
    tp_request(0x3F, 4, (const uint8_t *)"z", 1, &reply);
    assert_int_equal(reply.cmd, 0xBF);
    assert_int_equal(reply.dlen, 3);
    tp_request(0x50, 5, (const uint8_t *)"!", 1, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_VALUE);
    assert_int_equal(reply.dlen, 2);
    tp_request(0x50, 6, (const uint8_t *)"?", 1, &reply);
    assert_int_equal(status_of(&reply), FW_E_BAD_VALUE);
    assert_int_equal(reply.dlen, 3);
    tp_request(0x52, 7, NULL, 0, &reply);
    assert_int_equal(status_of(&reply), FW_OK);
    assert_int_equal(reply.dlen, 2);

    /* A restart forgets every table but the core's own. */
    assert_int_equal(fw_init(tp_platform(), tp_devices()), 0);
    tp_request(0x51, 8, NULL, 0, &reply);
    assert_int_equal(status_of(&reply), FW_E_UNKNOWN_COMMAND);
    tp_request(PROTO_CMD_HELLO, 9, NULL, 0, &reply);
    assert_int_equal(wire_get_u32(&reply.data[2 + 10]), 0x7F);
}

static void test_lost_frames_and_tx_seq(void **state)
{
    static const uint8_t seqs[] = {250, 251, 252, 255, 0, 1, 200, 201, 204};
    unsigned i;
    uint8_t last_tx_seq = 0;
    (void)state;
    for (i = 0; i < sizeof seqs; i++) {
        tp_request(PROTO_CMD_PARAM_COUNT, seqs[i], NULL, 0, &reply);
        if (i > 0) {
            assert_int_equal(reply.seq, (uint8_t)(last_tx_seq + 1)); /* our SEQ counts up */
        }
        last_tx_seq = reply.seq;
    }
    /* 252->255 loses 2, 255->0 wraps, 1->200 is a restart, 201->204 loses 2. */
    tp_request(PROTO_CMD_STATUS_GET, 205, NULL, 0, &reply);
    assert_int_equal(status_field(&reply, 9), 4);
}

static void test_hello_starts_a_new_seq_baseline(void **state)
{
    (void)state;
    tp_request(PROTO_CMD_PARAM_COUNT, 40, NULL, 0, &reply);
    tp_request(PROTO_CMD_PARAM_COUNT, 41, NULL, 0, &reply);
    /* A new PC session on the same line starts at SEQ 0 with a HELLO: no frames were lost. */
    tp_request(PROTO_CMD_HELLO, 0, NULL, 0, &reply);
    tp_request(PROTO_CMD_STATUS_GET, 1, NULL, 0, &reply);
    assert_int_equal(status_field(&reply, 9), 0);
    /* Without a HELLO the same jump is counted (a gap below 128). */
    tp_request(PROTO_CMD_PARAM_COUNT, 11, NULL, 0, &reply);
    tp_request(PROTO_CMD_STATUS_GET, 12, NULL, 0, &reply);
    assert_int_equal(status_field(&reply, 9), 9);
}

static void test_tx_full_drops_whole_frames(void **state)
{
    uint8_t seq_before;
    (void)state;
    tp_request(PROTO_CMD_PARAM_COUNT, 1, NULL, 0, &reply);
    seq_before = reply.seq;
    tp_tx_limit = 8; /* less than any reply frame */
    tp_send(PROTO_CMD_PARAM_COUNT, 2, NULL, 0);
    fw_poll();
    assert_false(tp_recv(&reply));
    tp_tx_limit = TP_TX_SIZE;
    tp_request(PROTO_CMD_STATUS_GET, 3, NULL, 0, &reply);
    assert_int_equal(status_field(&reply, 10), 1);        /* tx_dropped */
    assert_int_equal(reply.seq, (uint8_t)(seq_before + 2)); /* the PC sees the gap */
}

static void test_frame_error_once_per_cycle(void **state)
{
    static const uint8_t bad_crc[] = {0x7e, 0x0a, 0x00, 0x02, 0x01, 0x06, 0x00, 0x04, 0x00,
                                      0x00, 0x20, 0x04, 0x00, 0xdb, 0x66};
    static const uint8_t bad_len[] = {0x7e, 0x03, 0x00, 0x01, 0x00, 0x00, 0xee, 0xc8};
    (void)state;
    tp_send_raw(bad_crc, sizeof bad_crc);
    tp_send(PROTO_CMD_PARAM_COUNT, 0, NULL, 0); /* ends the bad frame, is answered */
    fw_poll();
    assert_true(tp_recv(&reply));
    assert_int_equal(reply.cmd, 0x90);
    assert_false(tp_recv(&reply)); /* FRAME_ERROR waits for the cycle */
    tp_cycle();
    assert_true(tp_recv_cmd(PROTO_MSG_FRAME_ERROR, &reply));
    assert_int_equal(reply.dlen, 9);
    assert_int_equal(reply.data[0], FW_E_BAD_CRC);
    assert_int_equal(wire_get_u32(&reply.data[1]), 1);
    assert_int_equal(wire_get_u32(&reply.data[5]), 0);

    tp_send_raw(bad_crc, sizeof bad_crc);
    tp_send_raw(bad_crc, sizeof bad_crc);
    tp_send_raw(bad_len, sizeof bad_len);
    tp_send_raw((const uint8_t *)"\x7e", 1);
    fw_poll();
    tp_cycle();
    assert_true(tp_recv_cmd(PROTO_MSG_FRAME_ERROR, &reply));
    assert_int_equal(reply.data[0], FW_E_BAD_LENGTH); /* the latest kind */
    assert_int_equal(wire_get_u32(&reply.data[1]), 3);
    assert_int_equal(wire_get_u32(&reply.data[5]), 1);
    assert_false(tp_recv_cmd(PROTO_MSG_FRAME_ERROR, &reply));
    tp_cycle();
    assert_false(tp_recv_cmd(PROTO_MSG_FRAME_ERROR, &reply));
}

static void test_reinit_gives_fresh_state(void **state)
{
    uint8_t req[4];
    uint16_t count = param_count();
    (void)state;
    wire_put_u16(req, find_param("core.led_blink_ms"));
    wire_put_u16(&req[2], 100);
    tp_request(PROTO_CMD_PARAM_SET, 7, req, 4, &reply);
    tp_cycle();
    sched_timer_tick();
    sched_timer_tick();
    fw_flags.estop = 1;
    assert_int_equal(fw_init(tp_platform(), tp_devices()), 0);
    fw_start();
    assert_int_equal(sched_stats.cycle_counter, 0);
    assert_int_equal(sched_stats.overruns, 0);
    assert_int_equal(fw_flags.estop, 0);
    assert_int_equal(proto_link.decoder.good, 0);
    assert_true(tp_recv(&reply));
    assert_int_equal(reply.seq, 0); /* TX SEQ restarts */
    tp_drain();
    tp_request(PROTO_CMD_PARAM_GET, 0, req, 2, &reply);
    assert_int_equal(wire_get_u16(&reply.data[5]), 500);
    assert_int_equal(param_count(), count); /* registered afresh, not twice */
}

static void test_link_reset_forgets_seq_and_partial_frame(void **state)
{
    uint8_t wire[64];
    size_t n = frame_encode(PROTO_CMD_PARAM_COUNT, 9, NULL, 0, wire, sizeof wire);
    (void)state;
    tp_request(PROTO_CMD_PARAM_COUNT, 100, NULL, 0, &reply);
    tp_send_raw(wire, n - 3); /* the old client vanished mid-frame */
    fw_poll();
    fw_link_changed(0);
    fw_link_changed(1);
    assert_int_equal(fw_flags.link_up, 1);
    tp_request(PROTO_CMD_STATUS_GET, 0, NULL, 0, &reply); /* a new client starts at 0 */
    assert_int_equal(status_field(&reply, 9), 0);
    assert_int_equal(status_field(&reply, 8), 0);
}

static void test_incomplete_platform_refused(void **state)
{
    fw_platform_t broken = *tp_platform();
    fw_devices_t no_adc = *tp_devices();
    (void)state;
    broken.mem_regions = NULL;
    assert_int_equal(fw_init(&broken, tp_devices()), -1);
    assert_int_equal(fw_init(NULL, tp_devices()), -1);
    no_adc.adc_read = NULL;
    assert_int_equal(fw_init(tp_platform(), &no_adc), -1);
    assert_int_equal(fw_init(tp_platform(), NULL), -1);
}

/* The agent alone on its four required hooks: it answers, and does without the rest. */
static void test_agent_on_required_hooks_only(void **state)
{
    static fw_platform_t bare;
    uint8_t req[16];
    size_t n;
    (void)state;
    tp_reset();
    bare = *tp_platform();
    bare.clock_ns = NULL;
    bare.storage_read = NULL;
    bare.storage_write = NULL;
    bare.irq_lock = NULL;
    bare.irq_unlock = NULL;
    bare.build_id = NULL;
    bare.mem_regions = NULL;
    assert_int_equal(agent_init(&bare), 0);
    tp_request(PROTO_CMD_HELLO, 0, NULL, 0, &reply);
    assert_int_equal(status_of(&reply), FW_OK);
    assert_int_equal(wire_get_u32(&reply.data[2 + 10]), 0x7F); /* no MOTION: not registered */
    assert_int_equal(reply.data[2 + 22], 0);                   /* no build-id */

    n = put_addr(req, tp_ram);
    wire_put_u16(&req[n], 4);
    tp_request(PROTO_CMD_READ_MEM, 1, req, n + 2, &reply);
    assert_int_equal(status_of(&reply), FW_E_OUT_OF_RANGE); /* no regions: nothing readable */

    tp_request(PROTO_CMD_PARAM_SAVE, 2, NULL, 0, &reply);
    assert_int_equal(status_of(&reply), FW_E_STORAGE_ERROR);
    assert_int_equal(param_load(), FW_E_STORAGE_ERROR);

    tp_locks_taken = 0;
    sched_timer_tick();
    agent_poll();
    assert_true(sched_cycle_due());
    sched_run_cycle(); /* timed with time_us in place of clock_ns */
    agent_cycle_end();
    assert_int_equal(sched_stats.cycle_counter, 1);
    assert_int_equal(tp_locks_taken, 0);

    bare.pc_tx_space = NULL;
    assert_int_equal(agent_init(&bare), -1);
    assert_int_equal(agent_init(NULL), -1);
}

static void test_a_due_cycle_goes_before_the_rest_of_a_burst(void **state)
{
    unsigned i, answered = 0;
    uint32_t cycles;
    (void)state;
    tp_drain();
    for (i = 0; i < 40; i++) { /* 40 STATUS_GETs: several 64-byte chunks of the RX FIFO */
        tp_send(PROTO_CMD_STATUS_GET, (uint8_t)i, NULL, 0);
    }
    cycles = sched_stats.cycle_counter;
    sched_timer_tick(); /* the tick came before the loop got to the requests */
    fw_poll();
    while (tp_recv(&reply)) {
        answered += reply.cmd == (PROTO_CMD_STATUS_GET | PROTO_REPLY_FLAG);
    }
    assert_int_equal(sched_stats.cycle_counter, cycles + 1);
    assert_true(answered > 0);  /* the first chunk's requests */
    assert_true(answered < 40); /* the rest after the cycle */
    while (answered < 40) {
        unsigned before = answered;
        fw_poll();
        while (tp_recv(&reply)) {
            answered += reply.cmd == (PROTO_CMD_STATUS_GET | PROTO_REPLY_FLAG);
        }
        assert_true(answered > before); /* no cycle due: the next poll takes all the rest */
    }
    assert_int_equal(answered, 40);
    assert_int_equal(sched_stats.overruns, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_start_logs_firmware_started, setup),
        cmocka_unit_test(test_agent_on_required_hooks_only),
        cmocka_unit_test_setup(test_hello, setup),
        cmocka_unit_test_setup(test_read_mem, setup),
        cmocka_unit_test_setup(test_read_largest_block, setup),
        cmocka_unit_test_setup(test_write_mem, setup),
        cmocka_unit_test_setup(test_protected_state_refuses_writes, setup),
        cmocka_unit_test_setup(test_read_many, setup),
        cmocka_unit_test_setup(test_masked_write_on_flag_bitfield, setup),
        cmocka_unit_test_setup(test_mem_regions, setup),
        cmocka_unit_test_setup(test_params_over_the_link, setup),
        cmocka_unit_test_setup(test_param_change_logged_at_debug, setup),
        cmocka_unit_test_setup(test_param_storage_commands, setup),
        cmocka_unit_test_setup(test_log_level_filters, setup),
        cmocka_unit_test_setup(test_status_period, setup),
        cmocka_unit_test_setup(test_status_get_counts, setup),
        cmocka_unit_test_setup(test_unknown_commands, setup),
        cmocka_unit_test_setup(test_command_tables, setup),
        cmocka_unit_test_setup(test_lost_frames_and_tx_seq, setup),
        cmocka_unit_test_setup(test_hello_starts_a_new_seq_baseline, setup),
        cmocka_unit_test_setup(test_tx_full_drops_whole_frames, setup),
        cmocka_unit_test_setup(test_frame_error_once_per_cycle, setup),
        cmocka_unit_test_setup(test_reinit_gives_fresh_state, setup),
        cmocka_unit_test_setup(test_link_reset_forgets_seq_and_partial_frame, setup),
        cmocka_unit_test_setup(test_incomplete_platform_refused, setup),
        cmocka_unit_test_setup(test_a_due_cycle_goes_before_the_rest_of_a_burst, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
