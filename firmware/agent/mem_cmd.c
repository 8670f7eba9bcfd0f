/*
 * mem_cmd.c - the memory requests of the PC protocol: READ_MEM, WRITE_MEM, READ_MANY,
 * MASKED_WRITE and MEM_REGIONS, on top of the bounds-checked access in mem.c.
 *
 * Each handler checks the request's shape before mem.c checks the ranges, so a malformed
 * request never reaches memory at all.
 */
#include "mem_cmd.h"

#include <string.h>

#include "mem.h"
#include "proto.h"
#include "wire.h"

#define ADDR_SIZE ((size_t)PROTO_ADDRESS_SIZE)

static void h_read_mem(const frame_t *req, proto_reply_t *r)
{
    uint64_t addr;
    uint16_t len;
    if (req->dlen != ADDR_SIZE + 2u) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    addr = wire_get_uint(req->data, ADDR_SIZE);
    len = wire_get_u16(&req->data[ADDR_SIZE]);
    if (len == 0) {
        r->status = FW_E_BAD_LENGTH;
    } else if (len > PROTO_REPLY_PAYLOAD_MAX) {
        r->status = FW_E_TOO_LARGE;
    } else {
        r->status = mem_read(addr, r->payload, len);
        r->len = len;
    }
}

static void h_write_mem(const frame_t *req, proto_reply_t *r)
{
    if (req->dlen < ADDR_SIZE + 1u) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    r->status = mem_write(wire_get_uint(req->data, ADDR_SIZE), &req->data[ADDR_SIZE],
                          req->dlen - ADDR_SIZE);
}

static void h_read_many(const frame_t *req, proto_reply_t *r)
{
    const size_t entry = ADDR_SIZE + 2u;
    uint8_t count;
    uint32_t total = 0;
    size_t i;
    size_t pos = 0;

    if (req->dlen < 1u) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    count = req->data[0];
    if (count == 0 || req->dlen != 1u + count * entry) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    for (i = 0; i < count; i++) {
        const uint8_t *e = &req->data[1u + i * entry];
        uint16_t len = wire_get_u16(&e[ADDR_SIZE]);
        if (len == 0) {
            r->status = FW_E_BAD_LENGTH;
            return;
        }
        if (!mem_range_ok(wire_get_uint(e, ADDR_SIZE), len, FW_MEM_READABLE)) {
            /* The one error reply with a payload: which range was refused. */
            r->status = FW_E_OUT_OF_RANGE;
            r->payload[0] = (uint8_t)i;
            r->len = 1;
            r->payload_on_error = 1;
            return;
        }
        total += len;
    }
    if (total > PROTO_REPLY_PAYLOAD_MAX) {
        r->status = FW_E_TOO_LARGE;
        return;
    }
    /* One locked pass, so the ranges form a consistent snapshot of one moment. */
    fw_platform_lock();
    for (i = 0; i < count; i++) {
        const uint8_t *e = &req->data[1u + i * entry];
        uint16_t len = wire_get_u16(&e[ADDR_SIZE]);
        (void)mem_read(wire_get_uint(e, ADDR_SIZE), &r->payload[pos], len);
        pos += len;
    }
    fw_platform_unlock();
    r->len = pos;
}

static void h_masked_write(const frame_t *req, proto_reply_t *r)
{
    uint8_t width;
    const uint8_t *value;
    if (req->dlen < ADDR_SIZE + 1u) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    width = req->data[ADDR_SIZE];
    if (width < 1u || width > 8u) {
        r->status = FW_E_BAD_VALUE;
        return;
    }
    if (req->dlen != ADDR_SIZE + 1u + 2u * width) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    value = &req->data[ADDR_SIZE + 1u];
    r->status = mem_masked_write(wire_get_uint(req->data, ADDR_SIZE), value, value + width,
                                 width, r->payload);
    r->len = width;
}

static void h_mem_regions(const frame_t *req, proto_reply_t *r)
{
    size_t n = mem_region_count();
    size_t pos = 1;
    size_t i;
    if (req->dlen != 0) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    for (i = 0; i < n; i++) {
        const fw_mem_region_t *reg = mem_region(i);
        if (pos + 2u * ADDR_SIZE + 2u + strlen(reg->name) > PROTO_REPLY_PAYLOAD_MAX) {
            r->status = FW_E_TOO_LARGE;
            return;
        }
        wire_put_uint(&r->payload[pos], (uint64_t)reg->start, ADDR_SIZE);
        wire_put_uint(&r->payload[pos + ADDR_SIZE], (uint64_t)reg->length, ADDR_SIZE);
        pos += 2u * ADDR_SIZE;
        r->payload[pos++] = (uint8_t)(reg->flags & (FW_MEM_READABLE | FW_MEM_WRITABLE));
        pos = proto_put_text(r->payload, pos, reg->name);
    }
    r->payload[0] = (uint8_t)n;
    r->len = pos;
}

static const proto_command_t mem_commands[] = {
    {PROTO_CMD_READ_MEM, PROTO_CMD_READ_MEM, PROTO_CAP_MEMORY, h_read_mem},
    {PROTO_CMD_WRITE_MEM, PROTO_CMD_WRITE_MEM, PROTO_CAP_MEMORY, h_write_mem},
    {PROTO_CMD_READ_MANY, PROTO_CMD_READ_MANY, PROTO_CAP_READ_MANY, h_read_many},
    {PROTO_CMD_MASKED_WRITE, PROTO_CMD_MASKED_WRITE, PROTO_CAP_MASKED_WRITE, h_masked_write},
    {PROTO_CMD_MEM_REGIONS, PROTO_CMD_MEM_REGIONS, PROTO_CAP_MEMORY, h_mem_regions},
};

int mem_cmd_init(void)
{
    return PROTO_REGISTER_COMMANDS(mem_commands);
}
