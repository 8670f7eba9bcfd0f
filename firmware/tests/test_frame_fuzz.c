/*
 * test_frame_fuzz.c - hundreds of thousands of random and corrupted frames through the decoder.
 *
 * Three kinds of input, from a fixed-seed PRNG (FW_FUZZ_SEED overrides it; the seed is printed
 * so a failure can be replayed):
 *  - valid frames whose unstuffed content got 1-3 flipped bits, then stuffed: CRC-16 detects
 *    every error of up to 3 bits at these lengths, and a flipped LEN also breaks the DLEN check,
 *    so none may be accepted, and each must count as exactly one dropped frame;
 *  - valid frames with bytes flipped, inserted or deleted on the wire (framing damage);
 *  - pure random bytes, rich in SOF and ESC.
 * After every damaged input an intact frame follows, and it must come out exactly: the decoder
 * always resynchronises. ASan/UBSan watch the decoder's memory accesses throughout.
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
#include "wire.h"

#define CONTENT_FLIP_ROUNDS 100000u
#define WIRE_DAMAGE_ROUNDS 30000u
#define RANDOM_ROUNDS 30000u

static uint64_t rng_state;

static uint32_t rng(void)
{
    /* xorshift64*: small, fast, and good enough to spread bit flips. */
    rng_state ^= rng_state >> 12;
    rng_state ^= rng_state << 25;
    rng_state ^= rng_state >> 27;
    return (uint32_t)((rng_state * 2685821657736338717ull) >> 32);
}

static uint8_t random_byte(void)
{
    uint32_t r = rng() % 8u;
    return r == 0 ? FRAME_SOF : (r == 1 ? FRAME_ESC : (uint8_t)rng());
}

static size_t random_dlen(void)
{
    uint32_t r = rng() % 16u;
    if (r == 0) {
        return rng() % (FW_MAX_PAYLOAD + 1u);
    }
    return r < 3 ? 0 : rng() % 48u;
}

typedef struct {
    uint8_t cmd, seq;
    size_t dlen;
    uint8_t data[FW_MAX_PAYLOAD];
} plain_t;

static void random_frame(plain_t *p)
{
    size_t i;
    p->cmd = (uint8_t)rng();
    p->seq = (uint8_t)rng();
    p->dlen = random_dlen();
    for (i = 0; i < p->dlen; i++) {
        p->data[i] = random_byte();
    }
}

/* Unstuffed content of a frame: LEN, body, CRC. */
static size_t content_of(const plain_t *p, uint8_t *out)
{
    wire_put_u16(&out[0], (uint16_t)(p->dlen + 4u));
    out[2] = p->cmd;
    out[3] = p->seq;
    wire_put_u16(&out[4], (uint16_t)p->dlen);
    memcpy(&out[6], p->data, p->dlen);
    wire_put_u16(&out[6 + p->dlen], crc16_compute(out, 6 + p->dlen));
    return p->dlen + 8u;
}

static size_t stuff(const uint8_t *content, size_t n, uint8_t *out)
{
    size_t pos = 0, i;
    out[pos++] = FRAME_SOF;
    for (i = 0; i < n; i++) {
        if (content[i] == FRAME_SOF || content[i] == FRAME_ESC) {
            out[pos++] = FRAME_ESC;
            out[pos++] = (uint8_t)(content[i] ^ FRAME_ESC_XOR);
        } else {
            out[pos++] = content[i];
        }
    }
    return pos;
}

static frame_decoder_t dec;
static unsigned accepted;

static void feed(const uint8_t *bytes, size_t n, const plain_t *expect_last)
{
    size_t i;
    frame_t f;
    for (i = 0; i < n; i++) {
        if (frame_decode_byte(&dec, bytes[i], &f) == FRAME_OK) {
            accepted++;
            assert_true(f.dlen <= FW_MAX_PAYLOAD);
            if (expect_last != NULL) {
                assert_int_equal(f.cmd, expect_last->cmd);
                assert_int_equal(f.seq, expect_last->seq);
                assert_int_equal(f.dlen, expect_last->dlen);
                assert_memory_equal(f.data, expect_last->data, f.dlen);
            }
        }
    }
}

/* An intact frame must always come out after whatever came before. */
static void check_resync(void)
{
    static plain_t good;
    static uint8_t content[FRAME_CONTENT_MAX], wire[FRAME_WIRE_MAX];
    unsigned before = accepted;
    random_frame(&good);
    feed(wire, stuff(content, content_of(&good, content), wire), &good);
    assert_int_equal(accepted, before + 1u);
}

static void test_bit_flips_never_accepted(void **state)
{
    static plain_t p;
    static uint8_t content[FRAME_CONTENT_MAX], wire[FRAME_WIRE_MAX];
    uint32_t round;
    uint32_t dropped_before;
    (void)state;
    frame_decoder_init(&dec);
    accepted = 0;
    for (round = 0; round < CONTENT_FLIP_ROUNDS; round++) {
        size_t n, flips, k;
        unsigned before = accepted;
        random_frame(&p);
        n = content_of(&p, content);
        flips = 1u + rng() % 3u;
        for (k = 0; k < flips; k++) {
            size_t bit = rng() % (n * 8u);
            content[bit / 8u] ^= (uint8_t)(1u << (bit % 8u));
        }
        /* Flips that cancel out leave the frame intact; do not count that as a test. */
        {
            static uint8_t original[FRAME_CONTENT_MAX];
            if (content_of(&p, original) == n && memcmp(original, content, n) == 0) {
                continue;
            }
        }
        dropped_before = dec.crc_errors + dec.bad_frames;
        feed(wire, stuff(content, n, wire), NULL);
        check_resync();
        assert_int_equal(accepted, before + 1u); /* only the intact follower */
        assert_int_equal(dec.crc_errors + dec.bad_frames, dropped_before + 1u);
    }
}

static void test_wire_damage_resyncs(void **state)
{
    static plain_t p;
    static uint8_t content[FRAME_CONTENT_MAX], wire[FRAME_WIRE_MAX + 8];
    uint32_t round;
    (void)state;
    frame_decoder_init(&dec);
    accepted = 0;
    for (round = 0; round < WIRE_DAMAGE_ROUNDS; round++) {
        size_t n, at;
        random_frame(&p);
        n = stuff(content, content_of(&p, content), wire);
        at = 1u + rng() % (n - 1u);
        switch (rng() % 3u) {
        case 0:
            wire[at] ^= (uint8_t)(1u << (rng() % 8u));
            break;
        case 1: /* insert a byte */
            memmove(&wire[at + 1], &wire[at], n - at);
            wire[at] = random_byte();
            n++;
            break;
        default: /* delete a byte */
            memmove(&wire[at], &wire[at + 1], n - at - 1u);
            n--;
            break;
        }
        feed(wire, n, NULL);
        check_resync();
    }
}

static void test_random_bytes(void **state)
{
    static uint8_t noise[2048];
    uint32_t round;
    (void)state;
    frame_decoder_init(&dec);
    accepted = 0;
    for (round = 0; round < RANDOM_ROUNDS; round++) {
        size_t n = rng() % sizeof noise, i;
        for (i = 0; i < n; i++) {
            noise[i] = random_byte();
        }
        feed(noise, n, NULL);
        check_resync();
    }
    assert_true(dec.garbage_bytes > 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bit_flips_never_accepted),
        cmocka_unit_test(test_wire_damage_resyncs),
        cmocka_unit_test(test_random_bytes),
    };
    const char *seed = getenv("FW_FUZZ_SEED");
    rng_state = seed ? strtoull(seed, NULL, 0) : 0x5EEDF00DCAFEull;
    if (rng_state == 0) {
        rng_state = 1; /* xorshift never leaves 0 */
    }
    printf("fuzz seed 0x%llx\n", (unsigned long long)rng_state);
    return cmocka_run_group_tests(tests, NULL, NULL);
}
