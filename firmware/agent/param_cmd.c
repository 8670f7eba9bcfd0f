/*
 * param_cmd.c - the parameter requests of the PC protocol (see param_cmd.h).
 *
 * A change made from the PC and a failed save are logged, after the reply so that the reply
 * is not held up behind the message.
 */
#include "param_cmd.h"

#include "log.h"
#include "param.h"
#include "proto.h"
#include "wire.h"

static void h_param_count(const frame_t *req, proto_reply_t *r)
{
    if (req->dlen != 0) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    wire_put_u16(r->payload, param_count());
    r->len = 2;
}

/* The parameter a request names by its leading id u16; the value follows if value_follows. */
static const param_def_t *param_of(const frame_t *req, proto_reply_t *r, int value_follows)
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
static void put_param_value(uint16_t id, const param_def_t *def, proto_reply_t *r)
{
    wire_put_u16(r->payload, id);
    r->payload[2] = (uint8_t)def->type;
    (void)param_get(id, &r->payload[3]);
    r->len = 3u + param_type_size(def->type);
}

static void h_param_info(const frame_t *req, proto_reply_t *r)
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
    pos = proto_put_text(p, pos, def->name);
    pos = proto_put_text(p, pos, def->unit);
    pos = proto_put_text(p, pos, def->description);
    r->len = pos;
}

static void h_param_get(const frame_t *req, proto_reply_t *r)
{
    const param_def_t *def = param_of(req, r, 0);
    if (def != 0) {
        put_param_value(wire_get_u16(req->data), def, r);
    }
}

static void log_changed(uint16_t id)
{
    log_printf(LOG_LEVEL_DEBUG, "param %s changed", param_def(id)->name);
}

static void h_param_set(const frame_t *req, proto_reply_t *r)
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
        r->after_reply = log_changed;
        r->after_arg = id;
    }
}

static void log_save_failed(uint16_t unused)
{
    (void)unused;
    /* The PC's reply says so too, but a lost save is worth a line in every log view. */
    log_printf(LOG_LEVEL_ERROR, "parameter save failed: storage error");
}

static void h_param_storage(const frame_t *req, proto_reply_t *r)
{
    if (req->dlen != 0) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    if (req->cmd == PROTO_CMD_PARAM_SAVE) {
        r->status = param_save();
        if (r->status != FW_OK) {
            r->after_reply = log_save_failed;
        }
    } else if (req->cmd == PROTO_CMD_PARAM_LOAD) {
        r->status = param_load();
    } else {
        param_defaults();
    }
}

static const proto_command_t param_commands[] = {
    {PROTO_CMD_PARAM_COUNT, PROTO_CMD_PARAM_COUNT, PROTO_CAP_PARAMS, h_param_count},
    {PROTO_CMD_PARAM_INFO, PROTO_CMD_PARAM_INFO, PROTO_CAP_PARAMS, h_param_info},
    {PROTO_CMD_PARAM_GET, PROTO_CMD_PARAM_GET, PROTO_CAP_PARAMS, h_param_get},
    {PROTO_CMD_PARAM_SET, PROTO_CMD_PARAM_SET, PROTO_CAP_PARAMS, h_param_set},
    {PROTO_CMD_PARAM_SAVE, PROTO_CMD_PARAM_DEFAULTS, PROTO_CAP_PARAMS, h_param_storage},
};

int param_cmd_init(void)
{
    return PROTO_REGISTER_COMMANDS(param_commands);
}
