/*
 * test_sim.c - the built simulator library through its exported C API only: start-up, HELLO
 * with a real build-id, memory regions of the loaded library (relro refused, not crashed on;
 * the protocol's own state refused though it lies in a writable region),
 * virtual-time scheduling, storage file, back-pressure of both FIFOs, and an emergency stop
 * that comes before the first control cycle.
 * argv[1] is a scratch directory for storage files, argv[2] the library's linker map.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "frame.h"
#include "fwsim.h"
#include "wire.h"

#define A sizeof(void *)

static const char *scratch_dir;
static const char *map_path;
static frame_decoder_t dec;
static uint8_t out_buf[FWSIM_TX_BUFFER];
static uint8_t seq;

typedef struct {
    uint8_t cmd;
    uint16_t dlen;
    uint8_t data[FW_MAX_PAYLOAD];
} got_t;

static got_t got;

static void send_frame(uint8_t cmd, const uint8_t *data, size_t len)
{
    uint8_t wire[FRAME_WIRE_MAX];
    size_t n = frame_encode(cmd, seq++, data, len, wire, sizeof wire);
    assert_true(n > 0);
    assert_int_equal(fwsim_pc_to_fw(wire, n), n);
}

/* Drain the TX FIFO; keep the first frame with cmd in got. Returns how many such frames. */
static unsigned collect(uint8_t cmd)
{
    unsigned count = 0;
    size_t n, i;
    frame_t f;
    while ((n = fwsim_fw_to_pc(out_buf, sizeof out_buf)) > 0) {
        for (i = 0; i < n; i++) {
            frame_result_t r = frame_decode_byte(&dec, out_buf[i], &f);
            assert_true(r == FRAME_NONE || r == FRAME_OK);
            if (r == FRAME_OK && f.cmd == cmd) {
                if (count == 0) {
                    got.cmd = f.cmd;
                    got.dlen = f.dlen;
                    memcpy(got.data, f.data, f.dlen);
                }
                count++;
            }
        }
    }
    return count;
}

static void request(uint8_t cmd, const uint8_t *data, size_t len)
{
    send_frame(cmd, data, len);
    fwsim_advance_us(0);
    assert_int_equal(collect((uint8_t)(cmd | 0x80)), 1);
    assert_true(got.dlen >= 2);
}

static int setup(void **state)
{
    (void)state;
    assert_int_equal(fwsim_init(NULL), 0);
    frame_decoder_init(&dec);
    seq = 0;
    return 0;
}

static void test_start_and_hello(void **state)
{
    const uint8_t *p;
    uint64_t anchor;
    uint8_t req[16];
    size_t id_len, n, i, nonzero = 0;
    (void)state;
    assert_int_equal(collect(0xE0), 1);
    assert_memory_equal(&got.data[5], "firmware started", 16);

    request(0x01, NULL, 0);
    assert_int_equal(got.data[1], 0);
    p = &got.data[2];
    assert_int_equal(p[5], A);
    anchor = wire_get_uint(&p[14], 8);
    id_len = p[22];
    assert_int_equal(id_len, 20); /* --build-id=sha1 */
    for (i = 0; i < id_len; i++) {
        nonzero += p[23 + i] != 0;
    }
    assert_true(nonzero > 0);

    /* The anchor is the real fw_identity: the dynamic linker agrees, and it holds the name. */
    assert_true(anchor == (uint64_t)(uintptr_t)dlsym(RTLD_DEFAULT, "fw_identity"));
    n = 0;
    wire_put_uint(req, anchor, A);
    n += A;
    wire_put_u16(&req[n], 13);
    request(0x02, req, n + 2);
    assert_int_equal(got.data[1], 0);
    assert_memory_equal(&got.data[2], "humanoid-core", 13);
}

static void test_regions_of_loaded_library(void **state)
{
    const uint8_t *p;
    size_t count, i, pos = 1;
    int have_data = 0, have_relro = 0;
    uint64_t relro_start = 0;
    uint8_t req[16];
    (void)state;
    request(0x07, NULL, 0);
    assert_int_equal(got.data[1], 0);
    p = &got.data[2];
    count = p[0];
    assert_true(count >= 3);
    for (i = 0; i < count; i++) {
        uint64_t start = wire_get_uint(&p[pos], A);
        uint8_t flags = p[pos + 2 * A];
        uint8_t name_len = p[pos + 2 * A + 1];
        const char *name = (const char *)&p[pos + 2 * A + 2];
        if (name_len == 4 && memcmp(name, "data", 4) == 0) {
            assert_int_equal(flags, 3);
            have_data = 1;
        }
        if (name_len == 5 && memcmp(name, "relro", 5) == 0) {
            assert_int_equal(flags, 1);
            have_relro = 1;
            relro_start = start;
        }
        pos += 2 * A + 2 + name_len;
    }
    assert_int_equal(pos, got.dlen - 2);
    assert_true(have_data);
    assert_true(have_relro);

    /* Writing into relro would kill the process; the firmware must refuse it instead. */
    wire_put_uint(req, relro_start, A);
    req[A] = 0xAA;
    request(0x03, req, A + 1);
    assert_int_equal(got.data[1], 5); /* READ_ONLY */
    wire_put_u16(&req[A], 8);
    request(0x02, req, A + 2);
    assert_int_equal(got.data[1], 0); /* but it is readable */
}

/* The section of FW_PROTECTED state: readable, never writable, though "data" covers it. */
static void test_protected_state_of_loaded_library(void **state)
{
    char line[512];
    unsigned long long link_addr = 0, size = 0;
    const uint8_t *start, *stop;
    uint8_t req[16];
    uint8_t next;
    Dl_info info;
    FILE *map = fopen(map_path, "r");
    (void)state;
    /* Where the section is: its link-time address in the map plus the library's load base
     * (the bounds the linker defines for it are hidden inside the library). */
    assert_non_null(map);
    while (fgets(line, sizeof line, map) != NULL) {
        if (sscanf(line, "fw_protected %llx %llx", &link_addr, &size) == 2) {
            break;
        }
    }
    fclose(map);
    assert_true(size > 0);
    assert_true(dladdr((void *)fwsim_init, &info) != 0);
    start = (const uint8_t *)info.dli_fbase + link_addr;
    stop = start + size;

    wire_put_uint(req, (uint64_t)(uintptr_t)start, A);
    wire_put_u16(&req[A], 8);
    request(0x02, req, A + 2);
    assert_int_equal(got.data[1], 0); /* readable */
    req[A] = 0;
    request(0x03, req, A + 1);
    assert_int_equal(got.data[1], 5); /* READ_ONLY, and the firmware still answers */
    wire_put_uint(req, (uint64_t)(uintptr_t)(stop - 1), A);
    request(0x03, req, A + 1);
    assert_int_equal(got.data[1], 5);
    request(0x01, NULL, 0);
    assert_int_equal(got.data[1], 0);

    /* The byte right after the section is ordinary writable data (written with its value). */
    wire_put_uint(req, (uint64_t)(uintptr_t)stop, A);
    wire_put_u16(&req[A], 1);
    request(0x02, req, A + 2);
    assert_int_equal(got.data[1], 0);
    next = got.data[2];
    req[A] = next;
    request(0x03, req, A + 1);
    assert_int_equal(got.data[1], 0);
}

static void test_virtual_time(void **state)
{
    (void)state;
    (void)collect(0xE0);
    fwsim_advance_us(999999);
    assert_true(fwsim_time_us() == 999999);
    assert_int_equal(collect(0xE1), 1); /* at 500 ms; the one at 1000 ms is not due yet */
    assert_int_equal(wire_get_u32(&got.data[0]), 50);
    fwsim_advance_us(1);
    assert_int_equal(collect(0xE1), 1);
    assert_int_equal(wire_get_u32(&got.data[0]), 100);
    assert_int_equal(wire_get_u32(&got.data[11 * 4]), 1000); /* uptime_ms */

    /* Tiny steps cross each boundary exactly once. */
    {
        unsigned i;
        for (i = 0; i < 10000; i++) {
            fwsim_advance_us(3);
        }
    }
    request(0x06, NULL, 0);
    assert_int_equal(wire_get_u32(&got.data[2]), 103);
    assert_int_equal(wire_get_u32(&got.data[2 + 3 * 4]), 0); /* no overruns in virtual time */

    /* A restart resets time and counters. */
    assert_int_equal(fwsim_init(NULL), 0);
    assert_true(fwsim_time_us() == 0);
    frame_decoder_init(&dec);
    request(0x06, NULL, 0);
    assert_int_equal(wire_get_u32(&got.data[2]), 0);
}

static void test_storage_file(void **state)
{
    char path[1024];
    uint8_t req[4];
    uint16_t id = 0xFFFF, count, i;
    (void)state;
    snprintf(path, sizeof path, "%s/test_sim_params.bin", scratch_dir);
    unlink(path);
    assert_int_equal(fwsim_init(path), 0);
    frame_decoder_init(&dec);
    request(0x10, NULL, 0);
    count = wire_get_u16(&got.data[2]);
    for (i = 0; i < count && id == 0xFFFF; i++) {
        wire_put_u16(req, i);
        request(0x11, req, 2);
        if (got.data[2 + 12] == 17 && memcmp(&got.data[2 + 13], "core.led_blink_ms", 17) == 0) {
            id = i;
        }
    }
    assert_int_not_equal(id, 0xFFFF);
    wire_put_u16(req, id);
    wire_put_u16(&req[2], 1234);
    request(0x13, req, 4);
    assert_int_equal(got.data[1], 0);
    request(0x14, NULL, 0);
    assert_int_equal(got.data[1], 0);
    assert_int_equal(access(path, R_OK), 0);

    assert_int_equal(fwsim_init(path), 0); /* a fresh start loads the file */
    frame_decoder_init(&dec);
    request(0x12, req, 2);
    assert_int_equal(wire_get_u16(&got.data[5]), 1234);

    assert_int_equal(fwsim_init(NULL), 0); /* no storage: defaults, and saving fails */
    frame_decoder_init(&dec);
    request(0x12, req, 2);
    assert_int_equal(wire_get_u16(&got.data[5]), 500);
    request(0x14, NULL, 0);
    assert_int_equal(got.data[1], 9);
    unlink(path);
}

static void test_fifo_back_pressure(void **state)
{
    static uint8_t junk[FWSIM_RX_BUFFER + 100];
    uint8_t wire[64];
    size_t n = frame_encode(0x06, 0, NULL, 0, wire, sizeof wire);
    unsigned i, replies;
    (void)state;
    memset(junk, 0x55, sizeof junk);
    assert_int_equal(fwsim_pc_to_fw(junk, sizeof junk), FWSIM_RX_BUFFER);
    fwsim_advance_us(0);

    /* Far more STATUS_GET requests than the TX FIFO holds replies for, without draining. */
    for (i = 0; i < 3000; i++) {
        size_t sent = 0;
        n = frame_encode(0x06, (uint8_t)i, NULL, 0, wire, sizeof wire);
        while (sent < n) { /* the RX FIFO may take part of a frame; feed the rest later */
            sent += fwsim_pc_to_fw(wire + sent, n - sent);
            fwsim_advance_us(0);
        }
    }
    fwsim_advance_us(0);
    replies = collect(0x86);
    assert_true(replies > 100 && replies < 3000); /* whole frames only, the rest dropped */
    request(0x06, NULL, 0);
    assert_int_equal(wire_get_u32(&got.data[2 + 10 * 4]), 3000 - replies); /* tx_dropped */
}

/* An emergency stop that arrives before the first control cycle (a PC that connects at once)
 * is not undone by the start's torque-on (robot.torque_at_start): estop set, torque off. */
static void test_emergency_stop_before_the_first_cycle(void **state)
{
    (void)state;
    (void)collect(0xE0);
    request(0x48, NULL, 0); /* MOTION_CMD_EMERGENCY_STOP, served without moving time */
    assert_int_equal(got.data[1], 0);
    fwsim_advance_us(30000); /* three cycles: the start sequence has run */
    (void)collect(0xE0);
    request(0x49, NULL, 0); /* MOTION_CMD_STATE: flags 0x01 estop, 0x02 torque on */
    assert_int_equal(got.data[1], 0);
    assert_int_equal(got.data[2 + 4] & 0x03u, 0x01u);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_start_and_hello, setup),
        cmocka_unit_test_setup(test_regions_of_loaded_library, setup),
        cmocka_unit_test_setup(test_protected_state_of_loaded_library, setup),
        cmocka_unit_test_setup(test_virtual_time, setup),
        cmocka_unit_test_setup(test_storage_file, setup),
        cmocka_unit_test_setup(test_fifo_back_pressure, setup),
        cmocka_unit_test_setup(test_emergency_stop_before_the_first_cycle, setup),
    };
    if (argc < 3) {
        fprintf(stderr, "usage: %s SCRATCH_DIR LIBRARY_MAP\n", argv[0]);
        return 2;
    }
    scratch_dir = argv[1];
    map_path = argv[2];
    return cmocka_run_group_tests(tests, NULL, NULL);
}
