/*
 * test_stream.c - target-side streaming through the real dispatcher: STREAM_CONFIG, START,
 * STOP and INFO requests go into the fake UART, control cycles run, STREAM_DATA records come
 * out and are checked for their samples, cycle counters, sequence numbers, batching and the
 * refusals of configurations that do not fit the buffer or the link budget.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "fw_main.h"
#include "mem.h"
#include "proto.h"
#include "sched.h"
#include "stream.h"
#include "test_platform.h"
#include "wire.h"

#define A sizeof(void *)

static tp_frame_t reply;
static uint8_t req[FW_MAX_PAYLOAD];
static uint8_t seq;

static int setup(void **state)
{
    (void)state;
    tp_start_firmware();
    /* No periodic STATUS in the way of the records. */
    {
        uint8_t off[2] = {0, 0};
        tp_request(PROTO_CMD_SET_STATUS_PERIOD, seq++, off, 2, &reply);
    }
    return 0;
}

/* Header of a STREAM_CONFIG request; ranges follow via add_range. */
static size_t config_header(uint8_t stream, uint8_t tag, uint16_t divider, uint8_t batch,
                            uint8_t count)
{
    req[0] = stream;
    req[1] = tag;
    wire_put_u16(&req[2], divider);
    req[4] = batch;
    req[5] = count;
    return 6;
}

static size_t add_range(size_t pos, const void *addr, uint16_t len)
{
    wire_put_uint(&req[pos], (uint64_t)(uintptr_t)addr, A);
    wire_put_u16(&req[pos + A], len);
    return pos + A + 2u;
}

static uint8_t configure(uint8_t stream, uint8_t tag, uint16_t divider, uint8_t batch,
                         const void *addr, uint16_t len)
{
    size_t n = config_header(stream, tag, divider, batch, 1);
    n = add_range(n, addr, len);
    tp_request(PROTO_CMD_STREAM_CONFIG, seq++, req, n, &reply);
    return reply.data[1];
}

static uint8_t start_mask(uint8_t mask)
{
    tp_request(PROTO_CMD_STREAM_START, seq++, &mask, 1, &reply);
    return reply.data[1];
}

static uint8_t stop_mask(uint8_t mask)
{
    tp_request(PROTO_CMD_STREAM_STOP, seq++, &mask, 1, &reply);
    return reply.data[1];
}

static void test_hello_announces_streaming(void **state)
{
    (void)state;
    tp_request(PROTO_CMD_HELLO, seq++, NULL, 0, &reply);
    assert_true(wire_get_u32(&reply.data[2 + 10]) & PROTO_CAP_STREAMING);
}

static void test_records_carry_samples_cycles_and_sequence(void **state)
{
    uint32_t start_cycle;
    unsigned k;
    (void)state;
    assert_int_equal(configure(0, 7, 1, 2, &tp_ram[0], 4), FW_OK);
    assert_int_equal(wire_get_u16(&reply.data[2]), 4);       /* sample size */
    assert_int_equal(wire_get_u16(&reply.data[4]), 11 + 8);  /* record DATA length */
    assert_int_equal(start_mask(1), FW_OK);
    start_cycle = wire_get_u32(&reply.data[2]);
    assert_int_equal(start_cycle, sched_stats.cycle_counter);

    for (k = 0; k < 6; k++) {
        tp_ram[0] = (uint8_t)(0x10 + k); /* a value the cycle "computes" */
        tp_cycle();
        if (k % 2 == 0) {
            assert_false(tp_recv_cmd(PROTO_MSG_STREAM_DATA, &reply)); /* batch not full yet */
        } else {
            assert_true(tp_recv_cmd(PROTO_MSG_STREAM_DATA, &reply));
            assert_int_equal(reply.dlen, 19);
            assert_int_equal(reply.data[0], 0);     /* stream */
            assert_int_equal(reply.data[1], 7);     /* tag */
            assert_int_equal(reply.data[2], 2);     /* samples */
            assert_int_equal(wire_get_u32(&reply.data[3]), k - 1);  /* seq of the first */
            assert_int_equal(wire_get_u32(&reply.data[7]), start_cycle + k);  /* its cycle */
            assert_int_equal(reply.data[11], 0x10 + k - 1);
            assert_int_equal(reply.data[15], 0x10 + k);
        }
    }
    assert_int_equal(stream_table[0].records_sent, 3);
    assert_int_equal(stop_mask(1), FW_OK);
}

static void test_divider_samples_every_nth_cycle(void **state)
{
    uint32_t start_cycle;
    unsigned k;
    unsigned records = 0;
    (void)state;
    assert_int_equal(configure(1, 1, 3, 1, &tp_ram[8], 2), FW_OK);
    assert_int_equal(start_mask(2), FW_OK);
    start_cycle = wire_get_u32(&reply.data[2]);
    for (k = 1; k <= 9; k++) {
        tp_cycle();
        while (tp_recv_cmd(PROTO_MSG_STREAM_DATA, &reply)) {
            assert_int_equal(wire_get_u32(&reply.data[3]), records);
            assert_int_equal(wire_get_u32(&reply.data[7]), start_cycle + 1 + 3 * records);
            records++;
        }
    }
    assert_int_equal(records, 3); /* cycles 1, 4, 7 after the start */
    assert_int_equal(stop_mask(2), FW_OK);
}

static void test_stop_flushes_the_partial_batch(void **state)
{
    (void)state;
    assert_int_equal(configure(0, 3, 1, 5, &tp_ram[0], 4), FW_OK);
    assert_int_equal(start_mask(1), FW_OK);
    tp_cycle();
    tp_cycle();
    assert_false(tp_recv_cmd(PROTO_MSG_STREAM_DATA, &reply));
    tp_send(PROTO_CMD_STREAM_STOP, seq++, (const uint8_t[]){1}, 1);
    fw_poll();
    /* The record comes before the reply, so the PC has every sample when STOP returns. */
    assert_true(tp_recv(&reply));
    assert_int_equal(reply.cmd, PROTO_MSG_STREAM_DATA);
    assert_int_equal(reply.data[2], 2);
    assert_true(tp_recv(&reply));
    assert_int_equal(reply.cmd, PROTO_CMD_STREAM_STOP | 0x80u);
    assert_int_equal(reply.data[1], FW_OK);
    tp_cycle();
    assert_false(tp_recv_cmd(PROTO_MSG_STREAM_DATA, &reply));
}

static void test_two_streams_start_together(void **state)
{
    tp_frame_t a;
    tp_frame_t b;
    (void)state;
    assert_int_equal(configure(0, 10, 1, 1, &tp_ram[0], 4), FW_OK);
    assert_int_equal(configure(2, 12, 1, 1, &tp_ram[16], 8), FW_OK);
    assert_int_equal(start_mask(0x5), FW_OK);
    tp_cycle();
    assert_true(tp_recv_cmd(PROTO_MSG_STREAM_DATA, &a));
    assert_true(tp_recv_cmd(PROTO_MSG_STREAM_DATA, &b));
    assert_int_equal(a.data[0], 0);
    assert_int_equal(b.data[0], 2);
    assert_int_equal(b.dlen, 11 + 8);
    assert_int_equal(wire_get_u32(&a.data[7]), wire_get_u32(&b.data[7]));
    assert_int_equal(stop_mask(0x5), FW_OK);
}

static void test_refusals_change_nothing(void **state)
{
    size_t n;
    unsigned i;
    (void)state;
    assert_int_equal(configure(0, 1, 1, 1, &tp_ram[0], 4), FW_OK);
    /* Unknown stream, divider 0, batch 0. */
    assert_int_equal(configure(FW_STREAM_MAX, 1, 1, 1, &tp_ram[0], 4), FW_E_BAD_VALUE);
    assert_int_equal(configure(0, 2, 0, 1, &tp_ram[0], 4), FW_E_BAD_VALUE);
    assert_int_equal(configure(0, 2, 1, 0, &tp_ram[0], 4), FW_E_BAD_VALUE);
    /* A range outside every region, and one reaching past the end of RAM. */
    assert_int_equal(configure(0, 2, 1, 1, &tp_mem.guard1[0], 4), FW_E_OUT_OF_RANGE);
    assert_int_equal(configure(0, 2, 1, 1, &tp_ram[TP_RAM_SIZE - 2], 4), FW_E_OUT_OF_RANGE);
    /* Too many ranges. */
    n = config_header(0, 2, 1, 1, FW_STREAM_RANGES_MAX + 1);
    for (i = 0; i < FW_STREAM_RANGES_MAX + 1; i++) {
        n = add_range(n, &tp_ram[i], 1);
    }
    tp_request(PROTO_CMD_STREAM_CONFIG, seq++, req, n, &reply);
    assert_int_equal(reply.data[1], FW_E_TOO_LARGE);
    /* A batch that does not fit in one record. */
    assert_int_equal(configure(0, 2, 1, 5, &tp_ram[0], 250), FW_E_TOO_LARGE);
    /* Truncated request. */
    n = config_header(0, 2, 1, 1, 1);
    tp_request(PROTO_CMD_STREAM_CONFIG, seq++, req, n + A, &reply);
    assert_int_equal(reply.data[1], FW_E_BAD_LENGTH);
    /* START of a stream that is not configured; a mask naming no stream. */
    assert_int_equal(start_mask(0x2), FW_E_BAD_VALUE);
    assert_int_equal(start_mask(0), FW_E_BAD_VALUE);
    /* The first configuration is untouched by all of that. */
    assert_int_equal(stream_table[0].tag, 1);
    assert_int_equal(stream_table[0].sample_size, 4);
    assert_int_equal(stop_mask(1), FW_OK);
}

static void test_link_budget_is_enforced(void **state)
{
    static uint8_t big[1000];
    size_t n;
    uint16_t per_range;
    unsigned i;
    (void)state;
    /* 1000 bytes every 10 ms = 100 kB/s plus framing: more than the link gives streams. */
    tp_regions[tp_region_count].start = (uintptr_t)big;
    tp_regions[tp_region_count].length = sizeof big;
    tp_regions[tp_region_count].flags = FW_MEM_READABLE;
    strcpy(tp_regions[tp_region_count].name, "big");
    tp_region_count++;
    fw_platform_install(tp_platform());
    (void)mem_init(); /* the core reads the region table at start only */
    assert_true(stream_cost(1000, 1, 1) > STREAM_BUDGET_BYTES_PER_S);
    assert_int_equal(configure(0, 1, 1, 1, big, 1000), FW_E_OVER_BUDGET);
    /* Every other cycle fits, but then a second such stream does not. */
    assert_int_equal(configure(0, 1, 2, 1, big, 1000), FW_OK);
    assert_int_equal(wire_get_u32(&reply.data[14]), STREAM_BUDGET_BYTES_PER_S);
    assert_int_equal(configure(1, 1, 2, 1, big, 1000), FW_E_OVER_BUDGET);
    /* Reconfiguring stream 0 itself does not count its old share twice. */
    assert_int_equal(configure(0, 2, 2, 1, big, 1000), FW_OK);
    assert_int_equal(stop_mask(1), FW_OK);
    assert_int_equal(stream_budget_used(FW_STREAM_MAX), 0);
    /* 32 ranges of 4 bytes, every cycle: the workbench's 32-float case fits easily. */
    per_range = 4;
    n = config_header(0, 9, 1, 7, 32);
    for (i = 0; i < 32; i++) {
        n = add_range(n, &big[i * per_range], per_range);
    }
    tp_request(PROTO_CMD_STREAM_CONFIG, seq++, req, n, &reply);
    assert_int_equal(reply.data[1], FW_OK);
    assert_int_equal(wire_get_u16(&reply.data[2]), 128);
    assert_int_equal(stop_mask(1), FW_OK);
}

static void test_full_tx_buffer_drops_records_but_keeps_sequence(void **state)
{
    uint32_t seq0;
    (void)state;
    assert_int_equal(configure(0, 4, 1, 1, &tp_ram[0], 16), FW_OK);
    assert_int_equal(start_mask(1), FW_OK);
    tp_cycle();
    assert_true(tp_recv_cmd(PROTO_MSG_STREAM_DATA, &reply));
    seq0 = wire_get_u32(&reply.data[3]);
    tp_tx_limit = 8; /* smaller than a record */
    tp_cycle();
    tp_cycle();
    tp_tx_limit = TP_TX_SIZE;
    tp_cycle();
    assert_true(tp_recv_cmd(PROTO_MSG_STREAM_DATA, &reply));
    assert_int_equal(wire_get_u32(&reply.data[3]), seq0 + 3); /* the PC sees a gap of 2 */
    assert_int_equal(stream_table[0].records_dropped, 2);
    tp_request(PROTO_CMD_STREAM_INFO, seq++, NULL, 0, &reply);
    assert_int_equal(reply.data[1], FW_OK);
    assert_int_equal(reply.data[2], FW_STREAM_MAX);
    assert_int_equal(reply.data[2 + 12], STREAM_RUNNING);
    assert_int_equal(wire_get_u32(&reply.data[2 + 12 + 15]), 2); /* records dropped */
    assert_int_equal(stop_mask(1), FW_OK);
}

static void test_link_change_stops_every_stream(void **state)
{
    (void)state;
    assert_int_equal(configure(0, 4, 1, 1, &tp_ram[0], 4), FW_OK);
    assert_int_equal(start_mask(1), FW_OK);
    fw_link_changed(1);
    tp_cycle();
    assert_false(tp_recv_cmd(PROTO_MSG_STREAM_DATA, &reply));
    assert_int_equal(stream_table[0].state, STREAM_FREE);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup(test_hello_announces_streaming, setup),
        cmocka_unit_test_setup(test_records_carry_samples_cycles_and_sequence, setup),
        cmocka_unit_test_setup(test_divider_samples_every_nth_cycle, setup),
        cmocka_unit_test_setup(test_stop_flushes_the_partial_batch, setup),
        cmocka_unit_test_setup(test_two_streams_start_together, setup),
        cmocka_unit_test_setup(test_refusals_change_nothing, setup),
        cmocka_unit_test_setup(test_link_budget_is_enforced, setup),
        cmocka_unit_test_setup(test_full_tx_buffer_drops_records_but_keeps_sequence, setup),
        cmocka_unit_test_setup(test_link_change_stops_every_stream, setup),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
