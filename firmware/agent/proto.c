/*
 * proto.c - the frame I/O of the PC protocol, the handshake and the dispatcher (see proto.h).
 *
 * The dispatcher finds a request's handler in the registered command tables, lets it fill the
 * reply payload, wraps that in REQSEQ and STATUS and sends it, so every request gets exactly
 * one reply whatever goes wrong.
 */
#include "proto.h"

#include <string.h>

#include "fw_config.h"
#include "fw_errors.h"
#include "fw_identity.h"
#include "sched.h"
#include "wire.h"

#define REPLY_HEADER 2u
#define ADDR_SIZE ((size_t)PROTO_ADDRESS_SIZE)
#define RX_CHUNK 64u
#define ANCHOR_SYMBOL "fw_identity"

#if defined(__GNUC__)
/* The default identity, for a firmware that does not name itself (see fw_identity.h). */
__attribute__((weak)) FW_ANCHOR_VISIBLE const fw_identity_t fw_identity = {"firmware", "0"};
#endif

typedef struct {
    const proto_command_t *commands;
    size_t count;
} command_table_t;

proto_link_t proto_link FW_PROTECTED;

static command_table_t proto_tables[FW_PROTO_TABLES_MAX] FW_PROTECTED;
static size_t proto_table_count FW_PROTECTED;
static uint8_t proto_reply[FW_MAX_PAYLOAD];
static uint8_t proto_wire[FRAME_WIRE_MAX];

void proto_init(void)
{
    memset(&proto_link, 0, sizeof proto_link);
    frame_decoder_init(&proto_link.decoder);
    memset(proto_tables, 0, sizeof proto_tables);
    proto_table_count = 0;
}

static int overlaps(uint8_t first, uint8_t last)
{
    size_t t, i;
    for (t = 0; t < proto_table_count; t++) {
        for (i = 0; i < proto_tables[t].count; i++) {
            const proto_command_t *c = &proto_tables[t].commands[i];
            if (first <= c->last && c->first <= last) {
                return 1;
            }
        }
    }
    return 0;
}

int proto_register_commands(const proto_command_t *table, size_t count)
{
    size_t i, j;
    if (table == 0 || count == 0 || proto_table_count >= FW_PROTO_TABLES_MAX) {
        return -1;
    }
    for (i = 0; i < count; i++) {
        const proto_command_t *c = &table[i];
        /* HELLO is the protocol's own: a session must be able to open whatever is registered. */
        if (c->handler == 0 || c->first <= PROTO_CMD_HELLO || c->first > c->last ||
            c->last > PROTO_CMD_REQUEST_LAST || overlaps(c->first, c->last)) {
            return -1;
        }
        for (j = 0; j < i; j++) {
            if (c->first <= table[j].last && table[j].first <= c->last) {
                return -1;
            }
        }
    }
    proto_tables[proto_table_count].commands = table;
    proto_tables[proto_table_count].count = count;
    proto_table_count++;
    return 0;
}

static const proto_command_t *command_for(uint8_t cmd)
{
    size_t t, i;
    for (t = 0; t < proto_table_count; t++) {
        for (i = 0; i < proto_tables[t].count; i++) {
            const proto_command_t *c = &proto_tables[t].commands[i];
            if (cmd >= c->first && cmd <= c->last) {
                return c;
            }
        }
    }
    return 0;
}

/* The capabilities of everything registered: what HELLO promises the PC. */
static uint32_t capabilities(void)
{
    uint32_t caps = 0;
    size_t t, i;
    for (t = 0; t < proto_table_count; t++) {
        for (i = 0; i < proto_tables[t].count; i++) {
            caps |= proto_tables[t].commands[i].caps;
        }
    }
    return caps;
}

void proto_link_reset(void)
{
    frame_decoder_resync(&proto_link.decoder);
    proto_link.rx_seq_valid = 0;
}

int proto_send(uint8_t cmd, const uint8_t *data, size_t len)
{
    const fw_platform_t *platform = fw_platform();
    uint8_t seq = proto_link.tx_seq++;
    size_t n = frame_encode(cmd, seq, data, len, proto_wire, sizeof proto_wire);
    /* No platform yet (a log line before fw_set_platform, or a unit test without one): the
     * frame has nowhere to go and is counted as dropped. */
    if (n == 0 || platform == 0 || platform->pc_tx_space() < n) {
        proto_link.tx_dropped++;
        return -1;
    }
    if (platform->pc_write(proto_wire, n) != n) {
        /* The platform promised the space; a short write means a broken link, not a retry. */
        proto_link.tx_dropped++;
        return -1;
    }
    proto_link.tx_frames++;
    return 0;
}

size_t proto_put_text(uint8_t *out, size_t pos, const char *text)
{
    size_t n = strlen(text);
    if (n > 255u) {
        n = 255u;
    }
    out[pos++] = (uint8_t)n;
    memcpy(&out[pos], text, n);
    return pos + n;
}

/* --- the handshake ------------------------------------------------------------------------- */

static uint8_t target_byte_order(void)
{
    const uint16_t probe = 1;
    return *(const uint8_t *)&probe == 1u ? 0u : 1u;
}

static void h_hello(const frame_t *req, proto_reply_t *r)
{
    uint8_t *p = r->payload;
    uint8_t build_id[FW_BUILD_ID_MAX];
    size_t id_len;
    size_t pos;
    if (req->dlen != 0) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    id_len = fw_platform()->build_id != 0 ? fw_platform()->build_id(build_id, sizeof build_id) : 0u;
    if (id_len > sizeof build_id) {
        id_len = 0; /* a platform bug; better no build-id than a wrong one */
    }
    wire_put_u16(&p[0], PROTO_VERSION);
    wire_put_u16(&p[2], FW_MAX_PAYLOAD);
    p[4] = target_byte_order();
    p[5] = (uint8_t)ADDR_SIZE;
    wire_put_u32(&p[6], FW_CYCLE_PERIOD_US);
    wire_put_u32(&p[10], capabilities());
    wire_put_uint(&p[14], (uint64_t)(uintptr_t)&fw_identity, 8);
    pos = 22;
    p[pos++] = (uint8_t)id_len;
    memcpy(&p[pos], build_id, id_len);
    pos += id_len;
    pos = proto_put_text(p, pos, fw_identity.name);
    pos = proto_put_text(p, pos, fw_identity.version);
    pos = proto_put_text(p, pos, ANCHOR_SYMBOL);
    r->len = pos;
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
    proto_reply_t r;
    const proto_command_t *command;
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
    r.payload_on_error = 0;
    r.after_reply = 0;
    r.after_arg = 0;

    if (req->cmd == 0 || req->cmd > PROTO_CMD_REQUEST_LAST) {
        reply_cmd = PROTO_CMD_ERROR;
        r.status = FW_E_UNKNOWN_COMMAND;
        r.payload[0] = req->cmd;
        r.len = 1;
    } else {
        reply_cmd = (uint8_t)(req->cmd | PROTO_REPLY_FLAG);
        if (req->cmd == PROTO_CMD_HELLO) {
            h_hello(req, &r);
        } else if ((command = command_for(req->cmd)) != 0) {
            command->handler(req, &r);
        } else {
            r.status = FW_E_UNKNOWN_COMMAND;
        }
        /* A handler that claims more than it may write is a bug; never send past the buffer. */
        if ((r.status != FW_OK && !r.payload_on_error) || r.len > PROTO_REPLY_PAYLOAD_MAX) {
            r.len = 0;
        }
    }
    proto_reply[0] = req->seq;
    proto_reply[1] = (uint8_t)r.status;
    (void)proto_send(reply_cmd, proto_reply, REPLY_HEADER + r.len);

    if (r.after_reply != 0) {
        r.after_reply(r.after_arg);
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
        /* A control cycle fell due while these requests were handled: it goes first, and the
         * bytes still in the platform's buffer wait for the next poll. A burst of requests
         * (the PC's pipelined parameter list, 217 of them) otherwise held the main loop here
         * for 14 cycles on the Cortex-M board. */
        if (sched_cycle_waiting()) {
            break;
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
