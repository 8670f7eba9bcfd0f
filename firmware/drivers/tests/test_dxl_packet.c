/*
 * Unit tests of the Dynamixel protocol 1.0 packet builders and status parser, including the
 * checksum examples of the Robotis e-manual.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <cmocka.h>

#include "dxl_packet.h"

/* PING and READ are the e-manual's examples. The WRITE example in REFERENCE.md
 * (01 05 03 0C 64 -> AA) contradicts its own formula (the bytes sum to 0x79, so ~ gives 0x86)
 * and its LEN (5 means two data bytes, but one follows); we check the formula's result. */
static void test_manual_checksum_examples(void **state)
{
    const uint8_t write_body[] = {0x01, 0x05, 0x03, 0x0C, 0x64};
    const uint8_t ping_body[] = {0x01, 0x02, 0x01};
    const uint8_t read_body[] = {0x01, 0x04, 0x02, 0x2B, 0x01};
    (void)state;
    assert_int_equal(dxl_checksum(write_body, sizeof write_body), 0x86);
    assert_int_equal(dxl_checksum(ping_body, sizeof ping_body), 0xFB);
    assert_int_equal(dxl_checksum(read_body, sizeof read_body), 0xCC);
}

static void test_builders_match_manual_packets(void **state)
{
    uint8_t buf[32];
    const uint8_t data = 0x64;
    /* WRITE 0x64 at 0x0C to servo 1: LEN = 1 address + 1 data + 2 = 4; ~0x78 = 0x87. */
    const uint8_t write_pkt[] = {0xFF, 0xFF, 0x01, 0x04, 0x03, 0x0C, 0x64, 0x87};
    const uint8_t ping_pkt[] = {0xFF, 0xFF, 0x01, 0x02, 0x01, 0xFB};
    const uint8_t read_pkt[] = {0xFF, 0xFF, 0x01, 0x04, 0x02, 0x2B, 0x01, 0xCC};
    (void)state;
    assert_int_equal(dxl_build_write(buf, sizeof buf, 1, 0x0C, &data, 1), sizeof write_pkt);
    assert_memory_equal(buf, write_pkt, sizeof write_pkt);
    assert_int_equal(dxl_build_ping(buf, sizeof buf, 1), sizeof ping_pkt);
    assert_memory_equal(buf, ping_pkt, sizeof ping_pkt);
    assert_int_equal(dxl_build_read(buf, sizeof buf, 1, 0x2B, 1), sizeof read_pkt);
    assert_memory_equal(buf, read_pkt, sizeof read_pkt);
}

static void test_sync_write_layout(void **state)
{
    uint8_t buf[64];
    const uint8_t ids[] = {1, 2, 3};
    const uint8_t data[] = {0x10, 0x02, 0x20, 0x03, 0x30, 0x01};
    size_t n;
    (void)state;
    n = dxl_build_sync_write(buf, sizeof buf, 30, 2, ids, data, 3);
    /* LEN = (L + 1) * n + 4 */
    assert_int_equal(buf[3], (2 + 1) * 3 + 4);
    assert_int_equal(n, (size_t)buf[3] + 4u);
    assert_int_equal(buf[2], DXL_ID_BROADCAST);
    assert_int_equal(buf[4], DXL_INST_SYNC_WRITE);
    assert_int_equal(buf[5], 30);
    assert_int_equal(buf[6], 2);
    assert_int_equal(buf[7], 1);
    assert_int_equal(buf[8], 0x10);
    assert_int_equal(buf[10], 2);
    assert_int_equal(buf[13], 3);
    assert_int_equal(buf[15], 0x01);
    assert_int_equal(buf[n - 1], dxl_checksum(&buf[2], n - 3));
}

static void test_builders_reject_what_cannot_be_sent(void **state)
{
    uint8_t buf[DXL_MAX_PACKET + 8];
    uint8_t big[DXL_MAX_PACKET];
    const uint8_t ids[] = {1, 0xFE};
    const uint8_t data[] = {0, 0};
    (void)state;
    memset(big, 0, sizeof big);
    assert_int_equal(dxl_build_read(buf, sizeof buf, DXL_ID_BROADCAST, 36, 2), 0);
    assert_int_equal(dxl_build_read(buf, sizeof buf, 1, 36, 0), 0);
    assert_int_equal(dxl_build_write(buf, sizeof buf, 1, 30, big, sizeof big), 0);
    assert_int_equal(dxl_build_ping(buf, 5, 1), 0); /* capacity too small */
    assert_int_equal(dxl_build_sync_write(buf, sizeof buf, 30, 1, ids, data, 2), 0);
    assert_int_equal(dxl_build_ping(buf, sizeof buf, 0xFF), 0);
}

static void test_parse_valid_status_with_leading_garbage(void **state)
{
    uint8_t buf[32] = {0x00, 0x13, 0xFF};
    const uint8_t params[] = {0x20, 0x01};
    dxl_status_t st;
    size_t consumed;
    size_t n;
    (void)state;
    n = dxl_build(&buf[3], sizeof buf - 3, 7, DXL_ERR_OVERLOAD, params, 2);
    assert_int_equal(dxl_parse_status(buf, n + 3, &st, &consumed), DXL_PARSE_OK);
    assert_int_equal(consumed, n + 3);
    assert_int_equal(st.id, 7);
    assert_int_equal(st.error, DXL_ERR_OVERLOAD);
    assert_int_equal(st.param_count, 2);
    assert_int_equal(dxl_get_u16(st.params), 0x0120);
}

static void test_parse_incomplete_bad_checksum_bad_length(void **state)
{
    uint8_t buf[16];
    dxl_status_t st;
    size_t consumed;
    size_t n;
    const uint8_t bad_len[] = {0xFF, 0xFF, 0x01, 0x01, 0x00};
    const uint8_t noise[] = {0x12, 0x34, 0xFF};
    (void)state;
    n = dxl_build(buf, sizeof buf, 3, 0, NULL, 0);
    assert_int_equal(dxl_parse_status(buf, n - 1, &st, &consumed), DXL_PARSE_INCOMPLETE);
    assert_int_equal(consumed, 0);
    buf[n - 1] ^= 0x40u;
    assert_int_equal(dxl_parse_status(buf, n, &st, &consumed), DXL_PARSE_BAD_CHECKSUM);
    assert_int_equal(consumed, n);
    assert_int_equal(dxl_parse_status(bad_len, sizeof bad_len, &st, &consumed),
                     DXL_PARSE_BAD_LENGTH);
    /* Noise is dropped but a trailing FF is kept: it may start the next header. */
    assert_int_equal(dxl_parse_status(noise, sizeof noise, &st, &consumed),
                     DXL_PARSE_INCOMPLETE);
    assert_int_equal(consumed, 2);
    assert_int_equal(dxl_parse_status(noise, 0, &st, &consumed), DXL_PARSE_INCOMPLETE);
}

static void test_parse_triple_ff_header(void **state)
{
    uint8_t buf[16] = {0xFF};
    dxl_status_t st;
    size_t consumed;
    size_t n;
    (void)state;
    n = dxl_build(&buf[1], sizeof buf - 1, 4, 0, NULL, 0);
    assert_int_equal(dxl_parse_status(buf, n + 1, &st, &consumed), DXL_PARSE_OK);
    assert_int_equal(st.id, 4);
}

static void test_u16_is_little_endian_on_any_host(void **state)
{
    uint8_t b[2];
    (void)state;
    dxl_put_u16(b, 0x03FF);
    assert_int_equal(b[0], 0xFF);
    assert_int_equal(b[1], 0x03);
    assert_int_equal(dxl_get_u16(b), 0x03FF);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_manual_checksum_examples),
        cmocka_unit_test(test_builders_match_manual_packets),
        cmocka_unit_test(test_sync_write_layout),
        cmocka_unit_test(test_builders_reject_what_cannot_be_sent),
        cmocka_unit_test(test_parse_valid_status_with_leading_garbage),
        cmocka_unit_test(test_parse_incomplete_bad_checksum_bad_length),
        cmocka_unit_test(test_parse_triple_ff_header),
        cmocka_unit_test(test_u16_is_little_endian_on_any_host),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
