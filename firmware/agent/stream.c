/*
 * stream.c - target-side streaming (see stream.h and docs/protocol.md, "Streaming").
 *
 * Configuration requests are checked completely (shape, buffer fit, readable ranges, link
 * budget) before the stream table changes, so a refused request leaves every stream as it was.
 * Sampling copies all ranges of a stream under the platform's irq lock, so one sample is one
 * consistent moment even when a range spans several variables.
 */
#include "stream.h"

#include <string.h>

#include "mem.h"
#include "proto.h"
#include "sched.h"
#include "wire.h"


#define ADDR_SIZE ((size_t)PROTO_ADDRESS_SIZE)
#define CONFIG_FIXED 6u /* stream, tag, divider u16, batch, count */
#define INFO_FIXED 12u
#define INFO_PER_STREAM 19u

stream_t stream_table[FW_STREAM_MAX] FW_PROTECTED;


static void h_stream(const frame_t *req, proto_reply_t *r);

static const proto_command_t stream_commands[] = {
    {PROTO_CMD_STREAM_CONFIG, PROTO_CMD_STREAM_INFO, PROTO_CAP_STREAMING, h_stream},
};

void stream_init(void)
{
    memset(stream_table, 0, sizeof stream_table);
    (void)PROTO_REGISTER_COMMANDS(stream_commands);
}

void stream_reset(void)
{
    unsigned i;
    for (i = 0; i < FW_STREAM_MAX; i++) {
        stream_table[i].state = STREAM_FREE;
        stream_table[i].filled = 0;
        stream_table[i].bytes_per_s = 0;
    }
}

uint32_t stream_cost(uint16_t sample_size, uint8_t batch, uint16_t divider)
{
    uint64_t record = STREAM_FRAME_OVERHEAD + STREAM_HEADER_SIZE + (uint64_t)batch * sample_size;
    uint64_t period_us = (uint64_t)FW_CYCLE_PERIOD_US * divider * batch;
    /* Rounded up: the budget check must never let a stream through on a rounding error. */
    uint64_t cost = (record * 1000000u + period_us - 1u) / period_us;
    return cost > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)cost;
}

uint32_t stream_budget_used(unsigned skip)
{
    uint64_t sum = 0;
    unsigned i;
    for (i = 0; i < FW_STREAM_MAX; i++) {
        if (i != skip && stream_table[i].state != STREAM_FREE) {
            sum += stream_table[i].bytes_per_s;
        }
    }
    return sum > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)sum;
}

/* Send the samples collected so far as one record (also a partial batch, on stop). */
static void stream_flush(uint8_t index)
{
    stream_t *s = &stream_table[index];
    uint32_t first_seq;
    if (s->filled == 0) {
        return;
    }
    first_seq = s->next_seq - s->filled;
    s->buffer[0] = index;
    s->buffer[1] = s->tag;
    s->buffer[2] = s->filled;
    wire_put_u32(&s->buffer[3], first_seq);
    wire_put_u32(&s->buffer[7], s->first_cycle);
    if (proto_send(PROTO_MSG_STREAM_DATA, s->buffer,
                   STREAM_HEADER_SIZE + (size_t)s->filled * s->sample_size) == 0) {
        s->records_sent++;
    } else {
        /* The sequence numbers still advance, so the PC sees exactly which samples are gone. */
        s->records_dropped++;
    }
    s->filled = 0;
}

fw_status_t stream_configure(const uint8_t *data, size_t len, uint8_t *out, size_t *out_len)
{
    const size_t entry = ADDR_SIZE + 2u;
    uint8_t index;
    uint8_t batch;
    uint8_t count;
    uint16_t divider;
    uint32_t sample_size = 0;
    uint32_t cost;
    uint32_t used;
    stream_t *s;
    size_t i;

    if (len < CONFIG_FIXED) {
        return FW_E_BAD_LENGTH;
    }
    index = data[0];
    divider = wire_get_u16(&data[2]);
    batch = data[4];
    count = data[5];
    if (len != CONFIG_FIXED + (size_t)count * entry) {
        return FW_E_BAD_LENGTH;
    }
    if (index >= FW_STREAM_MAX || divider == 0 || batch == 0 || count == 0) {
        return FW_E_BAD_VALUE;
    }
    if (count > FW_STREAM_RANGES_MAX) {
        return FW_E_TOO_LARGE;
    }
    for (i = 0; i < count; i++) {
        const uint8_t *e = &data[CONFIG_FIXED + i * entry];
        uint16_t n = wire_get_u16(&e[ADDR_SIZE]);
        if (n == 0) {
            return FW_E_BAD_LENGTH;
        }
        if (!mem_range_ok(wire_get_uint(e, ADDR_SIZE), n, FW_MEM_READABLE)) {
            return FW_E_OUT_OF_RANGE;
        }
        sample_size += n;
    }
    if (STREAM_HEADER_SIZE + (uint32_t)batch * sample_size > STREAM_RECORD_MAX) {
        return FW_E_TOO_LARGE;
    }
    cost = stream_cost((uint16_t)sample_size, batch, divider);
    used = stream_budget_used(index);
    if (cost > STREAM_BUDGET_BYTES_PER_S || used > STREAM_BUDGET_BYTES_PER_S - cost) {
        return FW_E_OVER_BUDGET;
    }

    s = &stream_table[index];
    if (s->state == STREAM_RUNNING) {
        stream_flush(index); /* the old configuration's last samples still reach the PC */
    }
    s->state = STREAM_CONFIGURED;
    s->tag = data[1];
    s->divider = divider;
    s->batch = batch;
    s->range_count = count;
    s->sample_size = (uint16_t)sample_size;
    s->bytes_per_s = cost;
    s->filled = 0;
    s->next_seq = 0;
    s->records_sent = 0;
    s->records_dropped = 0;
    for (i = 0; i < count; i++) {
        const uint8_t *e = &data[CONFIG_FIXED + i * entry];
        s->ranges[i].addr = (uintptr_t)wire_get_uint(e, ADDR_SIZE);
        s->ranges[i].len = wire_get_u16(&e[ADDR_SIZE]);
    }

    wire_put_u16(&out[0], (uint16_t)sample_size);
    wire_put_u16(&out[2], (uint16_t)(STREAM_HEADER_SIZE + batch * sample_size));
    wire_put_u32(&out[4], cost);
    wire_put_u32(&out[8], used + cost);
    wire_put_u32(&out[12], STREAM_BUDGET_BYTES_PER_S);
    *out_len = 16;
    return FW_OK;
}

/* The mask byte of START and STOP: FW_OK if every stream it names is at least configured. */
static fw_status_t check_mask(const uint8_t *data, size_t len)
{
    unsigned i;
    if (len != 1u) {
        return FW_E_BAD_LENGTH;
    }
    if (data[0] == 0 || (data[0] >> FW_STREAM_MAX) != 0) {
        return FW_E_BAD_VALUE;
    }
    for (i = 0; i < FW_STREAM_MAX; i++) {
        if ((data[0] & (1u << i)) && stream_table[i].state == STREAM_FREE) {
            return FW_E_BAD_VALUE;
        }
    }
    return FW_OK;
}

fw_status_t stream_start(const uint8_t *data, size_t len, uint8_t *out, size_t *out_len)
{
    fw_status_t status = check_mask(data, len);
    unsigned i;
    if (status != FW_OK) {
        return status;
    }
    for (i = 0; i < FW_STREAM_MAX; i++) {
        stream_t *s = &stream_table[i];
        if (data[0] & (1u << i)) {
            if (s->state == STREAM_RUNNING) {
                stream_flush((uint8_t)i);
            }
            s->state = STREAM_RUNNING;
            s->countdown = 1; /* the first sample: at the end of the next cycle */
            s->filled = 0;
            s->next_seq = 0;
        }
    }
    wire_put_u32(out, sched_stats.cycle_counter);
    *out_len = 4;
    return FW_OK;
}

fw_status_t stream_stop(const uint8_t *data, size_t len, uint8_t *out, size_t *out_len)
{
    fw_status_t status = check_mask(data, len);
    unsigned i;
    (void)out;
    if (status != FW_OK) {
        return status;
    }
    for (i = 0; i < FW_STREAM_MAX; i++) {
        if (data[0] & (1u << i)) {
            if (stream_table[i].state == STREAM_RUNNING) {
                stream_flush((uint8_t)i);
            }
            stream_table[i].state = STREAM_FREE;
            stream_table[i].bytes_per_s = 0;
        }
    }
    *out_len = 0;
    return FW_OK;
}

fw_status_t stream_info(const uint8_t *data, size_t len, uint8_t *out, size_t *out_len)
{
    size_t pos = INFO_FIXED;
    unsigned i;
    (void)data;
    if (len != 0) {
        return FW_E_BAD_LENGTH;
    }
    out[0] = (uint8_t)FW_STREAM_MAX;
    out[1] = (uint8_t)FW_STREAM_RANGES_MAX;
    wire_put_u16(&out[2], (uint16_t)STREAM_RECORD_MAX);
    wire_put_u32(&out[4], STREAM_BUDGET_BYTES_PER_S);
    wire_put_u32(&out[8], stream_budget_used(FW_STREAM_MAX));
    for (i = 0; i < FW_STREAM_MAX; i++) {
        const stream_t *s = &stream_table[i];
        out[pos] = s->state;
        out[pos + 1] = s->tag;
        wire_put_u16(&out[pos + 2], s->divider);
        out[pos + 4] = s->batch;
        wire_put_u16(&out[pos + 5], s->sample_size);
        wire_put_u32(&out[pos + 7], s->next_seq);
        wire_put_u32(&out[pos + 11], s->records_sent);
        wire_put_u32(&out[pos + 15], s->records_dropped);
        pos += INFO_PER_STREAM;
    }
    *out_len = pos;
    return FW_OK;
}

fw_status_t stream_request(uint8_t cmd, const uint8_t *data, size_t len, uint8_t *out,
                           size_t *out_len)
{
    *out_len = 0;
    switch (cmd) {
    case PROTO_CMD_STREAM_CONFIG: return stream_configure(data, len, out, out_len);
    case PROTO_CMD_STREAM_START: return stream_start(data, len, out, out_len);
    case PROTO_CMD_STREAM_STOP: return stream_stop(data, len, out, out_len);
    case PROTO_CMD_STREAM_INFO: return stream_info(data, len, out, out_len);
    default: return FW_E_UNKNOWN_COMMAND;
    }
}

static void h_stream(const frame_t *req, proto_reply_t *r)
{
    r->status = stream_request(req->cmd, req->data, req->dlen, r->payload, &r->len);
}

static void stream_sample(stream_t *s)
{
    uint8_t *dst = &s->buffer[STREAM_HEADER_SIZE + (size_t)s->filled * s->sample_size];
    unsigned r;
    if (s->filled == 0) {
        s->first_cycle = sched_stats.cycle_counter;
    }
    fw_platform_lock();
    for (r = 0; r < s->range_count; r++) {
        /* Checked at configuration; mem_read checks again, as regions are the platform's. */
        if (mem_read(s->ranges[r].addr, dst, s->ranges[r].len) != FW_OK) {
            memset(dst, 0, s->ranges[r].len);
        }
        dst += s->ranges[r].len;
    }
    fw_platform_unlock();
    s->filled++;
    s->next_seq++;
}

void stream_cycle(void)
{
    unsigned i;
    for (i = 0; i < FW_STREAM_MAX; i++) {
        stream_t *s = &stream_table[i];
        if (s->state != STREAM_RUNNING || --s->countdown != 0) {
            continue;
        }
        s->countdown = s->divider;
        stream_sample(s);
        if (s->filled >= s->batch) {
            stream_flush((uint8_t)i);
        }
    }
}
