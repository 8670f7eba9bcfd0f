/*
 * proto.c - request handlers and the frame I/O of the PC protocol (see proto.h).
 *
 * Each handler checks its request completely (length, values, ranges) before it changes
 * anything, then fills the reply payload. The dispatcher wraps that payload in REQSEQ and
 * STATUS and sends it, so every request gets exactly one reply whatever goes wrong.
 */
#include "proto.h"

#include <string.h>

#include "fw_config.h"
#include "fw_errors.h"
#include "fw_main.h"
#include "log.h"
#include "mem.h"
#include "param.h"
#include "status.h"
#include "stream.h"
#include "wire.h"

#define REPLY_HEADER 2u
#define REPLY_PAYLOAD_MAX (FW_MAX_PAYLOAD - REPLY_HEADER)
#define ADDR_SIZE ((size_t)PROTO_ADDRESS_SIZE)
#define RX_CHUNK 64u
#define ANCHOR_SYMBOL "fw_identity"

proto_link_t proto_link;

static proto_ext_handler_t proto_ext_handler;
static uint8_t proto_reply[FW_MAX_PAYLOAD];
static uint8_t proto_wire[FRAME_WIRE_MAX];

/* What a handler produced: a status and, when OK, len payload bytes after the header. */
typedef struct {
    fw_status_t status;
    size_t len;
    uint8_t *payload;     /* proto_reply + REPLY_HEADER */
    uint16_t changed_param; /* PARAM_NO_ID, or the parameter a PARAM_SET changed */
    const char *error_log;  /* NULL, or a failure worth an ERROR message after the reply */
} reply_t;

void proto_init(void)
{
    memset(&proto_link, 0, sizeof proto_link);
    frame_decoder_init(&proto_link.decoder);
    proto_ext_handler = 0;
}

void proto_set_ext_handler(proto_ext_handler_t handler)
{
    proto_ext_handler = handler;
}

void proto_link_reset(void)
{
    frame_decoder_resync(&proto_link.decoder);
    proto_link.rx_seq_valid = 0;
}

int proto_send(uint8_t cmd, const uint8_t *data, size_t len)
{
    uint8_t seq = proto_link.tx_seq++;
    size_t n = frame_encode(cmd, seq, data, len, proto_wire, sizeof proto_wire);
    if (n == 0 || fw_platform()->pc_tx_space() < n) {
        proto_link.tx_dropped++;
        return -1;
    }
    if (fw_platform()->pc_write(proto_wire, n) != n) {
        /* The platform promised the space; a short write means a broken link, not a retry. */
        proto_link.tx_dropped++;
        return -1;
    }
    proto_link.tx_frames++;
    return 0;
}

/* --- handlers ------------------------------------------------------------------------------ */

static uint8_t target_byte_order(void)
{
    const uint16_t probe = 1;
    return *(const uint8_t *)&probe == 1u ? 0u : 1u;
}

/* Append a u8-length-prefixed string; returns the new position. */
static size_t put_text(uint8_t *out, size_t pos, const char *text)
{
    size_t n = strlen(text);
    if (n > 255u) {
        n = 255u;
    }
    out[pos++] = (uint8_t)n;
    memcpy(&out[pos], text, n);
    return pos + n;
}

static void h_hello(const frame_t *req, reply_t *r)
{
    uint8_t *p = r->payload;
    uint8_t build_id[FW_BUILD_ID_MAX];
    size_t id_len;
    size_t pos;
    if (req->dlen != 0) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    id_len = fw_platform()->build_id(build_id, sizeof build_id);
    if (id_len > sizeof build_id) {
        id_len = 0; /* a platform bug; better no build-id than a wrong one */
    }
    wire_put_u16(&p[0], PROTO_VERSION);
    wire_put_u16(&p[2], FW_MAX_PAYLOAD);
    p[4] = target_byte_order();
    p[5] = (uint8_t)ADDR_SIZE;
    wire_put_u32(&p[6], FW_CYCLE_PERIOD_US);
    wire_put_u32(&p[10], PROTO_CAP_MEMORY | PROTO_CAP_READ_MANY | PROTO_CAP_MASKED_WRITE |
                             PROTO_CAP_PARAMS | PROTO_CAP_LOG | PROTO_CAP_STATUS | PROTO_CAP_STREAMING |
                             (proto_ext_handler != 0 ? PROTO_CAP_MOTION : 0u));
    wire_put_uint(&p[14], (uint64_t)(uintptr_t)&fw_identity, 8);
    pos = 22;
    p[pos++] = (uint8_t)id_len;
    memcpy(&p[pos], build_id, id_len);
    pos += id_len;
    pos = put_text(p, pos, fw_identity.name);
    pos = put_text(p, pos, fw_identity.version);
    pos = put_text(p, pos, ANCHOR_SYMBOL);
    r->len = pos;
}

static void h_read_mem(const frame_t *req, reply_t *r)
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
    } else if (len > REPLY_PAYLOAD_MAX) {
        r->status = FW_E_TOO_LARGE;
    } else {
        r->status = mem_read(addr, r->payload, len);
        r->len = len;
    }
}

static void h_write_mem(const frame_t *req, reply_t *r)
{
    if (req->dlen < ADDR_SIZE + 1u) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    r->status = mem_write(wire_get_uint(req->data, ADDR_SIZE), &req->data[ADDR_SIZE],
                          req->dlen - ADDR_SIZE);
}

static void h_read_many(const frame_t *req, reply_t *r)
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
            r->status = FW_E_OUT_OF_RANGE;
            r->payload[0] = (uint8_t)i;
            r->len = 1;
            return;
        }
        total += len;
    }
    if (total > REPLY_PAYLOAD_MAX) {
        r->status = FW_E_TOO_LARGE;
        return;
    }
    /* One locked pass, so the ranges form a consistent snapshot of one moment. */
    fw_platform()->irq_lock();
    for (i = 0; i < count; i++) {
        const uint8_t *e = &req->data[1u + i * entry];
        uint16_t len = wire_get_u16(&e[ADDR_SIZE]);
        (void)mem_read(wire_get_uint(e, ADDR_SIZE), &r->payload[pos], len);
        pos += len;
    }
    fw_platform()->irq_unlock();
    r->len = pos;
}

static void h_masked_write(const frame_t *req, reply_t *r)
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

static void h_status_get(const frame_t *req, reply_t *r)
{
    if (req->dlen != 0) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    r->len = status_build(r->payload);
}

static void h_mem_regions(const frame_t *req, reply_t *r)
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
        if (pos + 2u * ADDR_SIZE + 2u + strlen(reg->name) > REPLY_PAYLOAD_MAX) {
            r->status = FW_E_TOO_LARGE;
            return;
        }
        wire_put_uint(&r->payload[pos], (uint64_t)reg->start, ADDR_SIZE);
        wire_put_uint(&r->payload[pos + ADDR_SIZE], (uint64_t)reg->length, ADDR_SIZE);
        pos += 2u * ADDR_SIZE;
        r->payload[pos++] = (uint8_t)(reg->flags & (FW_MEM_READABLE | FW_MEM_WRITABLE));
        pos = put_text(r->payload, pos, reg->name);
    }
    r->payload[0] = (uint8_t)n;
    r->len = pos;
}

static void h_param_count(const frame_t *req, reply_t *r)
{
    if (req->dlen != 0) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    wire_put_u16(r->payload, param_count());
    r->len = 2;
}

/* The parameter a request names by its leading id u16; the value follows if value_follows. */
static const param_def_t *param_of(const frame_t *req, reply_t *r, int value_follows)
{
    const param_def_t *def;
    if (req->dlen < 2u) {
        r->status = FW_E_BAD_LENGTH;
        return 0;
    }
    def = param_def(wire_get_u16(req->data));
    if (def == 0) {
        r->status = FW_E_UNKNOWN_PARAM;
        return 0;
    }
    if (req->dlen != 2u + (value_follows ? param_type_size(def->type) : 0u)) {
        r->status = FW_E_BAD_LENGTH;
        return 0;
    }
    return def;
}

/* id u16, type u8, value: the reply of PARAM_GET and PARAM_SET. */
static void put_param_value(uint16_t id, const param_def_t *def, reply_t *r)
{
    wire_put_u16(r->payload, id);
    r->payload[2] = (uint8_t)def->type;
    (void)param_get(id, &r->payload[3]);
    r->len = 3u + param_type_size(def->type);
}

static void h_param_info(const frame_t *req, reply_t *r)
{
    const param_def_t *def = param_of(req, r, 0);
    uint8_t *p = r->payload;
    size_t size;
    size_t pos;
    if (def == 0) {
        return;
    }
    size = param_type_size(def->type);
    wire_put_u16(p, wire_get_u16(req->data));
    p[2] = (uint8_t)def->type;
    p[3] = def->flags;
    pos = 4;
    param_value_encode(def->type, param_value(def), &p[pos]);
    pos += size;
    param_value_encode(def->type, def->min, &p[pos]);
    pos += size;
    param_value_encode(def->type, def->max, &p[pos]);
    pos += size;
    param_value_encode(def->type, def->def, &p[pos]);
    pos += size;
    /* At most 4 + 16 + 3 * 256 bytes: always fits in the minimum payload of 1022. */
    pos = put_text(p, pos, def->name);
    pos = put_text(p, pos, def->unit);
    pos = put_text(p, pos, def->description);
    r->len = pos;
}

static void h_param_get(const frame_t *req, reply_t *r)
{
    const param_def_t *def = param_of(req, r, 0);
    if (def != 0) {
        put_param_value(wire_get_u16(req->data), def, r);
    }
}

static void h_param_set(const frame_t *req, reply_t *r)
{
    const param_def_t *def = param_of(req, r, 1);
    uint16_t id;
    if (def == 0) {
        return;
    }
    id = wire_get_u16(req->data);
    r->status = param_set(id, &req->data[2]);
    if (r->status == FW_OK) {
        put_param_value(id, def, r);
        r->changed_param = id;
    }
}

static void h_param_storage(const frame_t *req, reply_t *r)
{
    if (req->dlen != 0) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    if (req->cmd == PROTO_CMD_PARAM_SAVE) {
        r->status = param_save();
        if (r->status != FW_OK) {
            /* The PC's reply says so too, but a lost save is worth a line in every log view. */
            r->error_log = "parameter save failed: storage error";
        }
    } else if (req->cmd == PROTO_CMD_PARAM_LOAD) {
        r->status = param_load();
    } else {
        param_defaults();
    }
}

static void h_set_log_level(const frame_t *req, reply_t *r)
{
    if (req->dlen != 1u) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    r->status = param_set(param_find("core.log_level"), req->data);
}

static void h_set_status_period(const frame_t *req, reply_t *r)
{
    uint16_t applied = 0;
    if (req->dlen != 2u) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    r->status = status_set_period(wire_get_u16(req->data), &applied);
    if (r->status == FW_OK) {
        wire_put_u16(r->payload, applied);
        r->len = 2;
    }
}

static void h_extension(const frame_t *req, reply_t *r)
{
    size_t len = 0;
    r->status = proto_ext_handler(req->cmd, req->data, req->dlen, r->payload, REPLY_PAYLOAD_MAX,
                                  &len);
    /* A handler that claims more than it may write is a bug; never send past the buffer. */
    r->len = len <= REPLY_PAYLOAD_MAX ? len : 0u;
}

/* Streaming (0x30-0x3F) lives in stream.c; this only adapts its handler to the dispatcher. */
static void h_stream(const frame_t *req, reply_t *r)
{
    r->status = stream_request(req->cmd, req->data, req->dlen, r->payload, &r->len);
}

typedef void (*handler_t)(const frame_t *req, reply_t *r);

static handler_t handler_for(uint8_t cmd)
{
    switch (cmd) {
    case PROTO_CMD_HELLO: return h_hello;
    case PROTO_CMD_READ_MEM: return h_read_mem;
    case PROTO_CMD_WRITE_MEM: return h_write_mem;
    case PROTO_CMD_READ_MANY: return h_read_many;
    case PROTO_CMD_MASKED_WRITE: return h_masked_write;
    case PROTO_CMD_STATUS_GET: return h_status_get;
    case PROTO_CMD_MEM_REGIONS: return h_mem_regions;
    case PROTO_CMD_PARAM_COUNT: return h_param_count;
    case PROTO_CMD_PARAM_INFO: return h_param_info;
    case PROTO_CMD_PARAM_GET: return h_param_get;
    case PROTO_CMD_PARAM_SET: return h_param_set;
    case PROTO_CMD_PARAM_SAVE:
    case PROTO_CMD_PARAM_LOAD:
    case PROTO_CMD_PARAM_DEFAULTS: return h_param_storage;
    case PROTO_CMD_SET_LOG_LEVEL: return h_set_log_level;
    case PROTO_CMD_SET_STATUS_PERIOD: return h_set_status_period;
    case PROTO_CMD_STREAM_CONFIG:
    case PROTO_CMD_STREAM_START:
    case PROTO_CMD_STREAM_STOP:
    case PROTO_CMD_STREAM_INFO: return h_stream;
    default:
        return (cmd >= PROTO_CMD_EXT_FIRST && proto_ext_handler != 0) ? h_extension : 0;
    }
}

/* --- dispatch ------------------------------------------------------------------------------ */

static void count_seq(uint8_t seq)
{
    if (proto_link.rx_seq_valid) {
        uint8_t gap = (uint8_t)(seq - (uint8_t)(proto_link.last_rx_seq + 1u));
        /* A jump of 128 or more is a restarted PC, not 128+ lost frames. */
        if (gap < 128u) {
            proto_link.rx_lost_frames += gap;
        }
    }
    proto_link.rx_seq_valid = 1;
    proto_link.last_rx_seq = seq;
}

static void dispatch(const frame_t *req)
{
    reply_t r;
    handler_t handler;
    uint8_t reply_cmd;

    if (req->cmd == PROTO_CMD_HELLO) {
        /* A HELLO opens a new PC session (over a serial line there is no connect event):
         * its SEQ is a new baseline, not a gap in the last session's count. */
        proto_link.rx_seq_valid = 0;
    }
    count_seq(req->seq);
    r.status = FW_OK;
    r.len = 0;
    r.payload = &proto_reply[REPLY_HEADER];
    r.changed_param = PARAM_NO_ID;
    r.error_log = 0;

    if (req->cmd == 0 || req->cmd > PROTO_CMD_REQUEST_LAST) {
        reply_cmd = PROTO_CMD_ERROR;
        r.status = FW_E_UNKNOWN_COMMAND;
        r.payload[0] = req->cmd;
        r.len = 1;
    } else {
        reply_cmd = (uint8_t)(req->cmd | PROTO_REPLY_FLAG);
        handler = handler_for(req->cmd);
        if (handler == 0) {
            r.status = FW_E_UNKNOWN_COMMAND;
        } else {
            handler(req, &r);
        }
        /* Payload only with OK, except READ_MANY's index of the bad range. */
        if (r.status != FW_OK &&
            !(req->cmd == PROTO_CMD_READ_MANY && r.status == FW_E_OUT_OF_RANGE)) {
            r.len = 0;
        }
    }
    proto_reply[0] = req->seq;
    proto_reply[1] = (uint8_t)r.status;
    (void)proto_send(reply_cmd, proto_reply, REPLY_HEADER + r.len);

    /* Logged after the reply so that the reply is not held up behind the message. */
    if (r.changed_param != PARAM_NO_ID) {
        log_printf(LOG_LEVEL_DEBUG, "param %s changed", param_def(r.changed_param)->name);
    }
    if (r.error_log != 0) {
        log_printf(LOG_LEVEL_ERROR, "%s", r.error_log);
    }
}

void proto_poll(void)
{
    uint8_t chunk[RX_CHUNK];
    size_t n;
    size_t i;
    frame_t frame;
    while ((n = fw_platform()->pc_read(chunk, sizeof chunk)) > 0) {
        for (i = 0; i < n; i++) {
            switch (frame_decode_byte(&proto_link.decoder, chunk[i], &frame)) {
            case FRAME_OK:
                dispatch(&frame);
                break;
            case FRAME_ERR_CRC:
                proto_link.frame_error_pending = FW_E_BAD_CRC;
                break;
            case FRAME_ERR_BAD:
                proto_link.frame_error_pending = FW_E_BAD_LENGTH;
                break;
            case FRAME_NONE:
            default:
                break;
            }
        }
    }
}

void proto_cycle(void)
{
    uint8_t msg[9];
    if (!proto_link.frame_error_pending) {
        return;
    }
    msg[0] = proto_link.frame_error_pending;
    wire_put_u32(&msg[1], proto_link.decoder.crc_errors);
    wire_put_u32(&msg[5], proto_link.decoder.bad_frames);
    proto_link.frame_error_pending = 0;
    (void)proto_send(PROTO_MSG_FRAME_ERROR, msg, sizeof msg);
}
