/*
 * stream.h - target-side streaming: memory sampled at the end of the control cycle and pushed
 * to the PC as STREAM_DATA records (docs/protocol.md, "Streaming").
 *
 * The PC configures up to FW_STREAM_MAX streams, each a list of address ranges and a divider of
 * the control rate. A running stream copies its ranges at the end of every divider-th cycle into
 * a fixed buffer and sends a record once `batch` samples are in it; batching is what keeps the
 * framing overhead small enough that almost every byte on the wire is sample data. Every record
 * carries the cycle counter and the sequence number of its first sample, so the PC can stamp
 * samples with target time and count the ones lost. A configuration that does not fit the record
 * buffer or the link's byte budget is refused whole, before anything changes.
 */
#ifndef STREAM_H
#define STREAM_H

#include <stddef.h>
#include <stdint.h>

#include "fw_config.h"
#include "fw_errors.h"
#include "fw_platform.h"

/* Record header: stream u8, tag u8, count u8, seq u32, cycle u32. */
#define STREAM_HEADER_SIZE 11u
/* The largest record DATA: header plus batch * sample size. */
#define STREAM_RECORD_MAX FW_MAX_PAYLOAD
/* Bytes a frame adds around its DATA (SOF, LEN, CMD, SEQ, DLEN, CRC), without stuffing. */
#define STREAM_FRAME_OVERHEAD 9u
/* What the streams may send per second, in wire bytes. */
#define STREAM_BUDGET_BYTES_PER_S \
    ((uint32_t)((uint64_t)FW_LINK_BYTES_PER_S * FW_STREAM_LINK_PERCENT / 100u))

typedef enum { STREAM_FREE = 0, STREAM_CONFIGURED = 1, STREAM_RUNNING = 2 } stream_state_t;

typedef struct {
    uintptr_t addr;
    uint16_t len;
} stream_range_t;

typedef struct {
    uint8_t state;        /* stream_state_t */
    uint8_t tag;          /* chosen by the PC, echoed in every record of this configuration */
    uint8_t batch;        /* samples per record */
    uint8_t range_count;
    uint16_t divider;     /* sample every divider-th cycle */
    uint16_t sample_size; /* sum of the range lengths */
    uint32_t bytes_per_s; /* this stream's share of the link budget */
    uint16_t countdown;   /* cycles until the next sample */
    uint8_t filled;       /* samples in buffer */
    uint32_t first_cycle; /* cycle counter of the buffer's first sample */
    uint32_t next_seq;    /* sequence number of the next sample */
    uint32_t records_sent;
    uint32_t records_dropped; /* records the TX buffer could not take */
    stream_range_t ranges[FW_STREAM_RANGES_MAX];
    uint8_t buffer[STREAM_RECORD_MAX];
} stream_t;

/* A global, like the other core state, so the workbench can also inspect it from memory. */
extern stream_t stream_table[FW_STREAM_MAX];

/* Forget every stream and register the requests 0x30-0x33 (after proto_init). */
void stream_init(void);

/* Stop and forget every stream (a new PC must not receive the old one's records). */
void stream_reset(void);

/* Wire bytes per second a stream of this shape needs (header, framing, no stuffing). */
uint32_t stream_cost(uint16_t sample_size, uint8_t batch, uint16_t divider);

/* Sum of stream_cost over every configured stream except `skip` (FW_STREAM_MAX: none). */
uint32_t stream_budget_used(unsigned skip);

/*
 * The request handlers, each given the request DATA; on FW_OK they write the reply payload to
 * out (room for FW_MAX_PAYLOAD - 2 bytes) and its length to *out_len.
 */
fw_status_t stream_configure(const uint8_t *data, size_t len, uint8_t *out, size_t *out_len);
fw_status_t stream_start(const uint8_t *data, size_t len, uint8_t *out, size_t *out_len);
fw_status_t stream_stop(const uint8_t *data, size_t len, uint8_t *out, size_t *out_len);
fw_status_t stream_info(const uint8_t *data, size_t len, uint8_t *out, size_t *out_len);

/* The requests 0x30..0x33 by command number; FW_E_UNKNOWN_COMMAND for any other. */
fw_status_t stream_request(uint8_t cmd, const uint8_t *data, size_t len, uint8_t *out,
                           size_t *out_len);

/* At the end of every control cycle: sample the running streams, send full records. */
void stream_cycle(void);

#endif /* STREAM_H */
