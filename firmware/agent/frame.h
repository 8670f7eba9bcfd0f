/*
 * frame.h - the PC protocol's frame layer: encoder and incremental decoder.
 *
 * Wire format (docs/protocol.md): SOF 0x7E, then byte-stuffed LEN u16 | CMD SEQ DLEN u16 DATA |
 * CRC u16, little-endian, CRC-16/CCITT-FALSE over LEN and the body. The decoder takes one byte
 * at a time, so it can run straight off a UART, and resynchronises on the next SOF after any
 * error. It keeps the counters the STATUS message reports.
 */
#ifndef FRAME_H
#define FRAME_H

#include <stddef.h>
#include <stdint.h>

#include "fw_config.h"

#define FRAME_SOF 0x7Eu
#define FRAME_ESC 0x7Du
#define FRAME_ESC_XOR 0x20u

/* Unstuffed bytes between SOF and the end: LEN, CMD, SEQ, DLEN, DATA, CRC. */
#define FRAME_OVERHEAD 8u
#define FRAME_CONTENT_MAX (FW_MAX_PAYLOAD + FRAME_OVERHEAD)
/* Worst case on the wire: every content byte stuffed, plus SOF. */
#define FRAME_WIRE_SIZE(dlen) (1u + 2u * ((size_t)(dlen) + FRAME_OVERHEAD))
#define FRAME_WIRE_MAX FRAME_WIRE_SIZE(FW_MAX_PAYLOAD)

/* A decoded frame; data points into the decoder and is valid until the next byte is fed. */
typedef struct {
    uint8_t cmd;
    uint8_t seq;
    uint16_t dlen;
    const uint8_t *data;
} frame_t;

typedef enum {
    FRAME_NONE = 0,    /* byte consumed, no frame finished */
    FRAME_OK,          /* a good frame is in *out */
    FRAME_ERR_CRC,     /* a frame was dropped for its CRC */
    FRAME_ERR_BAD      /* a frame was dropped for its length, DLEN, escape or truncation */
} frame_result_t;

typedef enum {
    FRAME_HUNT = 0,    /* outside a frame: bytes other than SOF are garbage */
    FRAME_CONTENT,     /* after SOF, collecting unstuffed content */
    FRAME_DISCARD      /* the current frame was rejected early; skip to the next SOF */
} frame_state_t;

typedef struct {
    frame_state_t state;
    uint8_t escaped;
    size_t len;           /* unstuffed content bytes collected */
    size_t expected;      /* LEN + 4 once LEN is known, else 0 */
    uint32_t good;
    uint32_t crc_errors;
    uint32_t bad_frames;
    uint32_t garbage_bytes;
    uint8_t buf[FRAME_CONTENT_MAX];
} frame_decoder_t;

/* Reset the decoder to hunting for SOF and zero its counters. */
void frame_decoder_init(frame_decoder_t *dec);

/* Forget a partial frame (after the link was lost) but keep the counters. */
void frame_decoder_resync(frame_decoder_t *dec);

/* Feed one received byte; on FRAME_OK *out holds the frame. */
frame_result_t frame_decode_byte(frame_decoder_t *dec, uint8_t byte, frame_t *out);

/*
 * Encode one frame into out; returns the wire length, or 0 if dlen exceeds FW_MAX_PAYLOAD or
 * out_max is too small (nothing useful is written then).
 */
size_t frame_encode(uint8_t cmd, uint8_t seq, const uint8_t *data, size_t dlen, uint8_t *out,
                    size_t out_max);

#endif /* FRAME_H */
