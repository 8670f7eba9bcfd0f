/*
 * frame.c - frame encoder and byte-at-a-time decoder (see frame.h).
 *
 * The decoder checks LEN as soon as its two bytes are in, so a corrupted length cannot make it
 * swallow the next frames while waiting for bytes that will never come: the SOF that starts the
 * next frame always ends the current one.
 */
#include "frame.h"

#include "crc16.h"
#include "wire.h"

void frame_decoder_init(frame_decoder_t *dec)
{
    dec->state = FRAME_HUNT;
    dec->escaped = 0;
    dec->len = 0;
    dec->expected = 0;
    dec->good = 0;
    dec->crc_errors = 0;
    dec->bad_frames = 0;
    dec->garbage_bytes = 0;
}

void frame_decoder_resync(frame_decoder_t *dec)
{
    dec->state = FRAME_HUNT;
    dec->escaped = 0;
    dec->len = 0;
    dec->expected = 0;
}

static void start_frame(frame_decoder_t *dec)
{
    dec->state = FRAME_CONTENT;
    dec->escaped = 0;
    dec->len = 0;
    dec->expected = 0;
}

static frame_result_t reject(frame_decoder_t *dec)
{
    dec->bad_frames++;
    dec->state = FRAME_DISCARD;
    return FRAME_ERR_BAD;
}

/* The content is complete: check CRC and DLEN, then hand out the frame. */
static frame_result_t finish(frame_decoder_t *dec, frame_t *out)
{
    size_t body_end = dec->len - 2u;
    uint16_t crc_rx = wire_get_u16(&dec->buf[body_end]);
    uint16_t len_field = wire_get_u16(&dec->buf[0]);
    uint16_t dlen;

    dec->state = FRAME_HUNT;
    if (crc16_compute(dec->buf, body_end) != crc_rx) {
        dec->crc_errors++;
        return FRAME_ERR_CRC;
    }
    dlen = wire_get_u16(&dec->buf[4]);
    if ((uint32_t)dlen + 4u != len_field) {
        dec->bad_frames++;
        return FRAME_ERR_BAD;
    }
    dec->good++;
    out->cmd = dec->buf[2];
    out->seq = dec->buf[3];
    out->dlen = dlen;
    out->data = &dec->buf[6];
    return FRAME_OK;
}

frame_result_t frame_decode_byte(frame_decoder_t *dec, uint8_t byte, frame_t *out)
{
    if (byte == FRAME_SOF) {
        /* A SOF right after SOF carries no frame and is harmless (usable as idle fill). */
        int partial = dec->state == FRAME_CONTENT && (dec->len > 0 || dec->escaped);
        start_frame(dec);
        if (partial) {
            dec->bad_frames++;
            return FRAME_ERR_BAD;
        }
        return FRAME_NONE;
    }
    switch (dec->state) {
    case FRAME_HUNT:
        dec->garbage_bytes++;
        return FRAME_NONE;
    case FRAME_DISCARD:
        return FRAME_NONE;
    case FRAME_CONTENT:
    default:
        break;
    }

    if (dec->escaped) {
        if (byte != (FRAME_SOF ^ FRAME_ESC_XOR) && byte != (FRAME_ESC ^ FRAME_ESC_XOR)) {
            return reject(dec);
        }
        dec->escaped = 0;
        byte ^= FRAME_ESC_XOR;
    } else if (byte == FRAME_ESC) {
        dec->escaped = 1;
        return FRAME_NONE;
    }

    dec->buf[dec->len++] = byte;
    if (dec->len == 2u) {
        uint16_t len_field = wire_get_u16(dec->buf);
        if (len_field < 4u || len_field > FW_MAX_PAYLOAD + 4u) {
            return reject(dec);
        }
        /* LEN counts the body; add the LEN field itself and the CRC. */
        dec->expected = (size_t)len_field + 4u;
        return FRAME_NONE;
    }
    if (dec->expected != 0 && dec->len == dec->expected) {
        return finish(dec, out);
    }
    return FRAME_NONE;
}

/* Append one content byte, stuffed; returns the new position or 0 when out is full. */
static size_t put_stuffed(uint8_t *out, size_t pos, size_t out_max, uint8_t byte)
{
    if (byte == FRAME_SOF || byte == FRAME_ESC) {
        if (pos + 2u > out_max) {
            return 0;
        }
        out[pos] = FRAME_ESC;
        out[pos + 1u] = (uint8_t)(byte ^ FRAME_ESC_XOR);
        return pos + 2u;
    }
    if (pos + 1u > out_max) {
        return 0;
    }
    out[pos] = byte;
    return pos + 1u;
}

size_t frame_encode(uint8_t cmd, uint8_t seq, const uint8_t *data, size_t dlen, uint8_t *out,
                    size_t out_max)
{
    uint8_t head[6];
    uint8_t tail[2];
    uint16_t crc;
    size_t pos = 1;
    size_t i;

    if (dlen > FW_MAX_PAYLOAD || out_max < 1u) {
        return 0;
    }
    wire_put_u16(&head[0], (uint16_t)(dlen + 4u));
    head[2] = cmd;
    head[3] = seq;
    wire_put_u16(&head[4], (uint16_t)dlen);
    crc = crc16_update(CRC16_INIT, head, sizeof head);
    crc = crc16_update(crc, data, dlen);
    wire_put_u16(tail, crc);

    out[0] = FRAME_SOF;
    for (i = 0; i < sizeof head && pos != 0; i++) {
        pos = put_stuffed(out, pos, out_max, head[i]);
    }
    for (i = 0; i < dlen && pos != 0; i++) {
        pos = put_stuffed(out, pos, out_max, data[i]);
    }
    for (i = 0; i < sizeof tail && pos != 0; i++) {
        pos = put_stuffed(out, pos, out_max, tail[i]);
    }
    return pos;
}
