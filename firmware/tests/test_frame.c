/*
 * test_frame.c - CRC and frame codec against tests/vectors/frames.txt (path in argv[1]), plus
 * stuffing, length limits, resynchronisation after garbage and the decoder's counters.
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "crc16.h"
#include "frame.h"

static const char *vectors_path;

#define HEX_MAX 4096u

typedef struct {
    uint8_t bytes[HEX_MAX];
    size_t len;
} blob_t;

static void parse_hex(const char *hex, blob_t *out)
{
    size_t n = strlen(hex);
    size_t i;
    out->len = 0;
    if (strcmp(hex, "-") == 0) {
        return;
    }
    assert_true(n % 2u == 0 && n / 2u <= HEX_MAX);
    for (i = 0; i < n; i += 2) {
        unsigned v;
        assert_int_equal(sscanf(&hex[i], "%2x", &v), 1);
        out->bytes[out->len++] = (uint8_t)v;
    }
}

/* Feed bytes; collect good frames (copied) and return how many came out. */
typedef struct {
    uint8_t cmd, seq;
    blob_t data;
} got_t;

static size_t feed(frame_decoder_t *dec, const uint8_t *bytes, size_t n, got_t *got,
                   size_t got_max)
{
    size_t count = 0, i;
    frame_t f;
    for (i = 0; i < n; i++) {
        if (frame_decode_byte(dec, bytes[i], &f) == FRAME_OK) {
            assert_true(count < got_max);
            got[count].cmd = f.cmd;
            got[count].seq = f.seq;
            memcpy(got[count].data.bytes, f.data, f.dlen);
            got[count].data.len = f.dlen;
            count++;
        }
    }
    return count;
}

static got_t got[4];
static blob_t first_wire;
static unsigned first_cmd, first_seq;

static void test_vectors(void **state)
{
    static char line[20000];
    static char a[9000], b[9000], c[9000], d[9000];
    static blob_t data, wire, encoded, crc_in;
    unsigned crcs = 0, frames = 0, bads = 0;
    FILE *fp = fopen(vectors_path, "r");
    (void)state;
    assert_non_null(fp);

    while (fgets(line, sizeof line, fp) != NULL) {
        frame_decoder_t dec;
        if (line[0] == '#' || line[0] == '\n') {
            continue;
        }
        if (sscanf(line, "crc %8999s %8999s", a, b) == 2) {
            unsigned expected;
            parse_hex(a, &crc_in);
            assert_int_equal(sscanf(b, "%x", &expected), 1);
            assert_int_equal(crc16_compute(crc_in.bytes, crc_in.len), expected);
            crcs++;
        } else if (sscanf(line, "frame %8999s %8999s %8999s %8999s", a, b, c, d) == 4) {
            unsigned cmd, seq;
            assert_int_equal(sscanf(a, "%x", &cmd), 1);
            assert_int_equal(sscanf(b, "%x", &seq), 1);
            parse_hex(c, &data);
            parse_hex(d, &wire);
            encoded.len = frame_encode((uint8_t)cmd, (uint8_t)seq, data.bytes, data.len,
                                       encoded.bytes, sizeof encoded.bytes);
            assert_int_equal(encoded.len, wire.len);
            assert_memory_equal(encoded.bytes, wire.bytes, wire.len);
            frame_decoder_init(&dec);
            assert_int_equal(feed(&dec, wire.bytes, wire.len, got, 4), 1);
            assert_int_equal(got[0].cmd, cmd);
            assert_int_equal(got[0].seq, seq);
            assert_int_equal(got[0].data.len, data.len);
            assert_memory_equal(got[0].data.bytes, data.bytes, data.len);
            assert_int_equal(dec.good, 1);
            assert_int_equal(dec.garbage_bytes + dec.bad_frames + dec.crc_errors, 0);
            if (frames == 0) {
                first_wire = wire;
                first_cmd = cmd;
                first_seq = seq;
            }
            frames++;
        } else if (sscanf(line, "bad %8999s %8999s", a, b) == 2) {
            assert_true(frames > 0); /* the file lists the frames first */
            parse_hex(b, &wire);
            frame_decoder_init(&dec);
            assert_int_equal(feed(&dec, wire.bytes, wire.len, got, 4), 0);
            assert_int_equal(feed(&dec, first_wire.bytes, first_wire.len, got, 4), 1);
            assert_int_equal(got[0].cmd, first_cmd);
            assert_int_equal(got[0].seq, first_seq);
            assert_int_equal(got[0].data.len, 0);
            if (strcmp(a, "crc") == 0) {
                assert_int_equal(dec.crc_errors, 1);
                assert_int_equal(dec.bad_frames, 0);
            } else {
                assert_int_equal(dec.crc_errors, 0);
                assert_int_equal(dec.bad_frames, 1);
            }
            bads++;
        } else {
            fail_msg("unparsed vector line: %s", line);
        }
    }
    fclose(fp);
    /* Make sure the file was really read, not silently empty. */
    assert_true(crcs >= 2 && frames >= 10 && bads >= 5);
}

static void test_crc_check_value(void **state)
{
    (void)state;
    assert_int_equal(crc16_compute((const uint8_t *)"123456789", 9), 0x29B1);
    /* Incremental use gives the same result as one pass. */
    assert_int_equal(crc16_update(crc16_compute((const uint8_t *)"1234", 4),
                                  (const uint8_t *)"56789", 5),
                     0x29B1);
}

static void test_stuffing(void **state)
{
    uint8_t data[] = {0x7E, 0x7D, 0x5E, 0x5D, 0x20};
    uint8_t out[FRAME_WIRE_MAX];
    size_t n = frame_encode(0x7E, 0x7D, data, sizeof data, out, sizeof out);
    size_t i;
    (void)state;
    assert_true(n > 0);
    assert_int_equal(out[0], FRAME_SOF);
    for (i = 1; i < n; i++) {
        assert_true(out[i] != FRAME_SOF);
        if (out[i] == FRAME_ESC) {
            assert_true(i + 1 < n);
            assert_true(out[i + 1] == 0x5E || out[i + 1] == 0x5D);
        }
    }
    /* cmd, seq and the two data bytes need escaping; LEN and DLEN do not, the CRC may. */
    {
        frame_decoder_t dec;
        size_t esc = 0;
        for (i = 1; i < n; i++) {
            esc += out[i] == FRAME_ESC;
        }
        assert_true(esc >= 4);
        assert_int_equal(n, 1 + 8 + sizeof data + esc);
        frame_decoder_init(&dec);
        assert_int_equal(feed(&dec, out, n, got, 4), 1);
        assert_int_equal(got[0].cmd, 0x7E);
        assert_int_equal(got[0].seq, 0x7D);
        assert_int_equal(got[0].data.len, sizeof data);
        assert_memory_equal(got[0].data.bytes, data, sizeof data);
    }
}

static void test_encode_limits(void **state)
{
    static uint8_t data[FW_MAX_PAYLOAD + 1];
    static uint8_t out[FRAME_WIRE_MAX + 16];
    (void)state;
    memset(data, 0x7E, sizeof data);
    /* All data stuffed: SOF, 6 plain header bytes, 2048 data bytes, 2-4 CRC bytes. */
    {
        size_t n = frame_encode(1, 2, data, FW_MAX_PAYLOAD, out, FRAME_WIRE_MAX);
        frame_decoder_t dec;
        assert_true(n >= 1 + 6 + 2 * FW_MAX_PAYLOAD + 2 && n <= 1 + 6 + 2 * FW_MAX_PAYLOAD + 4);
        assert_true(n <= FRAME_WIRE_MAX);
        frame_decoder_init(&dec);
        assert_int_equal(feed(&dec, out, n, got, 4), 1);
        assert_int_equal(got[0].data.len, FW_MAX_PAYLOAD);
        assert_memory_equal(got[0].data.bytes, data, FW_MAX_PAYLOAD);
    }
    assert_int_equal(frame_encode(1, 2, data, FW_MAX_PAYLOAD + 1, out, sizeof out), 0);
    /* A buffer one byte short is refused, and not written past its end. */
    {
        size_t need = frame_encode(1, 2, data, 10, out, sizeof out);
        assert_true(need > 0);
        memset(out, 0xA5, sizeof out);
        assert_int_equal(frame_encode(1, 2, data, 10, out, need - 1), 0);
        assert_int_equal(out[need - 1], 0xA5);
    }
}

static void test_max_payload_accepted_and_oversize_rejected(void **state)
{
    static uint8_t data[FW_MAX_PAYLOAD];
    static uint8_t out[FRAME_WIRE_MAX];
    frame_decoder_t dec;
    size_t n, i;
    uint8_t over[] = {0x7E, 0x05, 0x04}; /* LEN = 0x0405 = max_payload + 5 */
    (void)state;
    for (i = 0; i < sizeof data; i++) {
        data[i] = (uint8_t)(i * 7u);
    }
    n = frame_encode(9, 9, data, sizeof data, out, sizeof out);
    frame_decoder_init(&dec);
    assert_int_equal(feed(&dec, out, n, got, 4), 1);
    assert_int_equal(got[0].data.len, FW_MAX_PAYLOAD);

    frame_decoder_init(&dec);
    assert_int_equal(feed(&dec, over, sizeof over, got, 4), 0);
    assert_int_equal(dec.bad_frames, 1);
    /* The rest of the oversize frame is skipped, and the next frame decodes. */
    assert_int_equal(feed(&dec, data, 100, got, 4), 0);
    assert_int_equal(feed(&dec, out, n, got, 4), 1);
    assert_int_equal(dec.garbage_bytes, 0);
}

static void test_resync_after_garbage(void **state)
{
    uint8_t stream[256];
    uint8_t frame[64];
    size_t n = frame_encode(0x12, 0x34, (const uint8_t *)"abc", 3, frame, sizeof frame);
    size_t pos = 0;
    frame_decoder_t dec;
    (void)state;
    memcpy(&stream[pos], "\x01\x02\x03garbage", 10);
    pos += 10;
    memcpy(&stream[pos], frame, n);
    pos += n;
    memcpy(&stream[pos], "\xAA\xBB", 2);
    pos += 2;
    memcpy(&stream[pos], frame, n);
    pos += n;
    frame_decoder_init(&dec);
    assert_int_equal(feed(&dec, stream, pos, got, 4), 2);
    assert_int_equal(dec.garbage_bytes, 12);
    assert_int_equal(dec.good, 2);
    assert_int_equal(got[1].cmd, 0x12);
    assert_int_equal(got[1].seq, 0x34);
    assert_memory_equal(got[1].data.bytes, "abc", 3);
}

static void test_repeated_sof_is_not_an_error(void **state)
{
    uint8_t frame[64];
    size_t n = frame_encode(1, 1, NULL, 0, frame, sizeof frame);
    frame_decoder_t dec;
    (void)state;
    frame_decoder_init(&dec);
    assert_int_equal(feed(&dec, (const uint8_t *)"\x7E\x7E\x7E", 3, got, 4), 0);
    assert_int_equal(feed(&dec, frame, n, got, 4), 1);
    assert_int_equal(dec.bad_frames + dec.garbage_bytes + dec.crc_errors, 0);
}

static void test_truncated_then_resync_keeps_counters(void **state)
{
    uint8_t frame[64];
    size_t n = frame_encode(3, 4, (const uint8_t *)"0123456789", 10, frame, sizeof frame);
    frame_decoder_t dec;
    (void)state;
    frame_decoder_init(&dec);
    assert_int_equal(feed(&dec, frame, n - 4, got, 4), 0);
    frame_decoder_resync(&dec); /* the link dropped: the partial frame is forgotten */
    assert_int_equal(feed(&dec, frame, n, got, 4), 1);
    assert_int_equal(dec.bad_frames, 0);
    assert_int_equal(dec.good, 1);
    /* Without the resync, the SOF of the next frame ends the partial one as a bad frame. */
    assert_int_equal(feed(&dec, frame, n - 4, got, 4), 0);
    assert_int_equal(feed(&dec, frame, n, got, 4), 1);
    assert_int_equal(dec.bad_frames, 1);
    assert_int_equal(dec.good, 2);
}

int main(int argc, char **argv)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vectors),
        cmocka_unit_test(test_crc_check_value),
        cmocka_unit_test(test_stuffing),
        cmocka_unit_test(test_encode_limits),
        cmocka_unit_test(test_max_payload_accepted_and_oversize_rejected),
        cmocka_unit_test(test_resync_after_garbage),
        cmocka_unit_test(test_repeated_sof_is_not_an_error),
        cmocka_unit_test(test_truncated_then_resync_keeps_counters),
    };
    if (argc < 2) {
        fprintf(stderr, "usage: %s FRAMES_TXT\n", argv[0]);
        return 2;
    }
    vectors_path = argv[1];
    return cmocka_run_group_tests(tests, NULL, NULL);
}
