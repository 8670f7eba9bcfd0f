/*
 * status.c - STATUS record and its periodic transmission (see status.h).
 */
#include "status.h"

#include "fw_config.h"
#include "param.h"
#include "proto.h"
#include "sched.h"
#include "wire.h"

uint16_t status_period_ms;
volatile uint32_t fw_active_module;

static const param_def_t status_period_param = PARAM_U16(
    "core.status_period_ms", status_period_ms, 0, FW_STATUS_PERIOD_MAX_MS,
    FW_STATUS_PERIOD_DEFAULT_MS, PARAM_FLAG_PERSISTENT, "ms",
    "Period of the unsolicited STATUS message, rounded up to whole control cycles; 0 = off");

static uint32_t status_cycles_since_sent;
static uint8_t status_record[STATUS_RECORD_SIZE];

static void h_status_get(const frame_t *req, proto_reply_t *r);
static void h_set_status_period(const frame_t *req, proto_reply_t *r);

static const proto_command_t status_commands[] = {
    {PROTO_CMD_STATUS_GET, PROTO_CMD_STATUS_GET, PROTO_CAP_STATUS, h_status_get},
    {PROTO_CMD_SET_STATUS_PERIOD, PROTO_CMD_SET_STATUS_PERIOD, PROTO_CAP_STATUS,
     h_set_status_period},
};

void status_init(void)
{
    status_period_ms = FW_STATUS_PERIOD_DEFAULT_MS;
    fw_active_module = 0;
    status_cycles_since_sent = 0;
    (void)param_register(&status_period_param);
    (void)PROTO_REGISTER_COMMANDS(status_commands);
}

size_t status_build(uint8_t *out)
{
    const proto_link_t *link = &proto_link;
    uint32_t fields[STATUS_FIELDS];
    size_t i;
    fields[0] = sched_stats.cycle_counter;
    fields[1] = sched_stats.last_cycle_ns;
    fields[2] = sched_stats.max_cycle_ns;
    fields[3] = sched_stats.overruns;
    fields[4] = fw_active_module;
    fields[5] = link->decoder.good;
    fields[6] = link->tx_frames;
    fields[7] = link->decoder.crc_errors;
    fields[8] = link->decoder.bad_frames;
    fields[9] = link->rx_lost_frames;
    fields[10] = link->tx_dropped;
    fields[11] = sched_stats.uptime_ms;
    for (i = 0; i < STATUS_FIELDS; i++) {
        wire_put_u32(&out[4u * i], fields[i]);
    }
    return STATUS_RECORD_SIZE;
}

/* The period in control cycles, rounded up; 0 when off. */
static uint32_t period_cycles(uint16_t ms)
{
    return ((uint32_t)ms * 1000u + FW_CYCLE_PERIOD_US - 1u) / FW_CYCLE_PERIOD_US;
}

fw_status_t status_set_period(uint16_t ms, uint16_t *applied_ms)
{
    uint8_t bytes[2];
    uint32_t rounded = period_cycles(ms) * FW_CYCLE_PERIOD_US / 1000u;
    fw_status_t st;
    if (rounded > FW_STATUS_PERIOD_MAX_MS) {
        return FW_E_BAD_VALUE;
    }
    /* Through the registry, so the parameter's range check and locking apply here too. */
    wire_put_u16(bytes, (uint16_t)rounded);
    st = param_set(param_find(status_period_param.name), bytes);
    if (st == FW_OK) {
        *applied_ms = (uint16_t)rounded;
        status_cycles_since_sent = 0;
    }
    return st;
}

static void h_status_get(const frame_t *req, proto_reply_t *r)
{
    if (req->dlen != 0) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    r->len = status_build(r->payload);
}

static void h_set_status_period(const frame_t *req, proto_reply_t *r)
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

void status_cycle(void)
{
    uint32_t period = period_cycles(status_period_ms);
    if (period == 0) {
        status_cycles_since_sent = 0;
        return;
    }
    if (++status_cycles_since_sent >= period) {
        status_cycles_since_sent = 0;
        status_build(status_record);
        (void)proto_send(PROTO_MSG_STATUS, status_record, sizeof status_record);
    }
}
