/*
 * motion_cmd.c - decoding and answering the motion commands (see motion_cmd.h).
 *
 * Every request is checked completely before anything changes, as in the core's handlers.
 * Speeds travel as integers (mm/s, mrad/s) so the wire never carries a float NaN.
 */
#include "motion_cmd.h"

#include <string.h>

#include "attitude.h"
#include "fw_main.h"
#include "head_path.h"
#include "head_reflex.h"
#include "motion.h"
#include "motion_io.h"
#include "proto.h"
#include "special_action.h"
#include "walk.h"
#include "wire.h"

#define SA_BY_NAME 0xFFu

static void h_motion(const frame_t *req, proto_reply_t *r)
{
    r->status = motion_cmd_handle(req->cmd, req->data, req->dlen, r->payload,
                                  PROTO_REPLY_PAYLOAD_MAX, &r->len);
}

/* The whole firmware range 0x40-0x5F: the unused numbers are refused by motion_cmd_handle. */
static const proto_command_t motion_commands[] = {
    {PROTO_CMD_EXT_FIRST, PROTO_CMD_REQUEST_LAST, PROTO_CAP_MOTION, h_motion},
};

void motion_cmd_init(void)
{
    (void)PROTO_REGISTER_COMMANDS(motion_commands);
}

static int16_t to_i16(float v)
{
    float r = v < 0.0f ? v - 0.5f : v + 0.5f;
    if (r > 32767.0f) {
        return 32767;
    }
    if (r < -32768.0f) {
        return -32768;
    }
    return (int16_t)r;
}

static void put_i16(uint8_t *p, int16_t v)
{
    wire_put_u16(p, (uint16_t)v);
}

static int16_t get_i16(const uint8_t *p)
{
    uint16_t u = wire_get_u16(p);
    return u >= 0x8000u ? (int16_t)(-(int32_t)(0x10000u - u)) : (int16_t)u;
}

static void put_i32(uint8_t *p, float v)
{
    float r = v < 0.0f ? v - 0.5f : v + 0.5f;
    int32_t i = r > 2.0e9f ? 2000000000 : (r < -2.0e9f ? -2000000000 : (int32_t)r);
    wire_put_u32(p, (uint32_t)i);
}

static size_t put_modules(uint8_t *reply)
{
    reply[0] = motion_state.active;
    reply[1] = motion_state.requested;
    return 2;
}

static size_t build_state(uint8_t *r)
{
    uint8_t flags = 0;
    unsigned i;
    if (motion_state.estop) {
        flags |= 0x01u;
    }
    if (fw_flags.torque_on) {
        flags |= 0x02u;
    }
    if (head_reflex_state.active) {
        flags |= 0x04u;
    }
    if (attitude_state.calib_remaining > 0u) {
        flags |= 0x08u;
    }
    r[0] = motion_state.active;
    r[1] = motion_state.requested;
    r[2] = motion_state.phase;
    r[3] = motion_state.support;
    r[4] = flags;
    r[5] = head_path_state.path;
    r[6] = sa_state.playing;
    r[7] = 0;
    put_i16(&r[8], to_i16(walk_state.cmd_vx * 1000.0f));
    put_i16(&r[10], to_i16(walk_state.cmd_vy * 1000.0f));
    put_i16(&r[12], to_i16(walk_state.cmd_vyaw * 1000.0f));
    wire_put_u32(&r[14], head_reflex_state.triggers);
    wire_put_u32(&r[18], walk_state.steps);
    for (i = 0; i < 3u; i++) {
        put_i32(&r[22u + 4u * i], attitude_state.bias[i] * 1.0e6f);
    }
    return MOTION_STATE_REPLY_LEN;
}

fw_status_t motion_cmd_handle(uint8_t cmd, const uint8_t *d, size_t len, uint8_t *reply,
                              size_t reply_max, size_t *reply_len)
{
    *reply_len = 0;
    if (reply_max < MOTION_STATE_REPLY_LEN) {
        return FW_E_TOO_LARGE;
    }
    switch (cmd) {
    case MOTION_CMD_SELECT:
        if (len != 1u) {
            return FW_E_BAD_LENGTH;
        }
        if (motion_state.estop) {
            return FW_E_BUSY;
        }
        if (d[0] == MOTION_NONE || motion_request(d[0]) != 0) {
            return FW_E_BAD_VALUE;
        }
        *reply_len = put_modules(reply);
        return FW_OK;
    case MOTION_CMD_WALK: {
        if (len != 6u) {
            return FW_E_BAD_LENGTH;
        }
        if (motion_state.estop) {
            return FW_E_BUSY;
        }
        walk_set_velocity((float)get_i16(&d[0]) * 0.001f, (float)get_i16(&d[2]) * 0.001f,
                          (float)get_i16(&d[4]) * 0.001f);
        (void)motion_request(MOTION_WALK);
        put_i16(&reply[0], to_i16(walk_state.cmd_vx * 1000.0f));
        put_i16(&reply[2], to_i16(walk_state.cmd_vy * 1000.0f));
        put_i16(&reply[4], to_i16(walk_state.cmd_vyaw * 1000.0f));
        *reply_len = 6;
        return FW_OK;
    }
    case MOTION_CMD_STOP:
        if (len != 0u) {
            return FW_E_BAD_LENGTH;
        }
        if (!motion_state.estop) {
            walk_stop();
            (void)motion_request(MOTION_STAND);
        }
        *reply_len = put_modules(reply);
        return FW_OK;
    case MOTION_CMD_SPECIAL_ACTION: {
        uint8_t id;
        if (len < 1u) {
            return FW_E_BAD_LENGTH;
        }
        if (d[0] == SA_BY_NAME) {
            if (len < 2u || len > 33u) {
                return FW_E_BAD_LENGTH;
            }
            id = sa_find((const char *)&d[1], (uint8_t)(len - 1u));
        } else {
            if (len != 1u) {
                return FW_E_BAD_LENGTH;
            }
            id = d[0];
        }
        if (sa_action(id) == 0) {
            return FW_E_BAD_VALUE;
        }
        if (motion_state.estop || sa_state.playing != SA_NONE) {
            return FW_E_BUSY; /* one action at a time: the running one decides when it ends */
        }
        (void)sa_select(id);
        if (motion_state.active == MOTION_SPECIAL) {
            motion_state.restart = 1;
        } else {
            (void)motion_request(MOTION_SPECIAL);
        }
        reply[0] = id;
        *reply_len = 1;
        return FW_OK;
    }
    case MOTION_CMD_SPECIAL_INFO: {
        const kf_action_t *a;
        size_t n;
        if (len != 1u) {
            return FW_E_BAD_LENGTH;
        }
        a = sa_action(d[0]);
        if (a == 0) {
            return FW_E_BAD_VALUE;
        }
        n = strlen(a->name);
        reply[0] = SA_COUNT;
        reply[1] = d[0];
        reply[2] = a->state_count;
        reply[3] = (uint8_t)n;
        memcpy(&reply[4], a->name, n);
        *reply_len = 4u + n;
        return FW_OK;
    }
    case MOTION_CMD_HEAD_PATH:
        if (len != 7u) {
            return FW_E_BAD_LENGTH;
        }
        if (head_path_start(d[0], get_i16(&d[1]), get_i16(&d[3]), wire_get_u16(&d[5]),
                            motion_targets) != 0) {
            return FW_E_BAD_VALUE;
        }
        reply[0] = head_path_state.path;
        *reply_len = 1;
        return FW_OK;
    case MOTION_CMD_TORQUE:
        if (len != 1u) {
            return FW_E_BAD_LENGTH;
        }
        if (d[0] > 1u) {
            return FW_E_BAD_VALUE;
        }
        motion_set_torque(d[0]);
        reply[0] = (uint8_t)fw_flags.torque_on;
        *reply_len = 1;
        return FW_OK;
    case MOTION_CMD_CALIBRATE_GYRO:
        if (len != 2u) {
            return FW_E_BAD_LENGTH;
        }
        if (attitude_state.calib_remaining > 0u) {
            return FW_E_BUSY;
        }
        if (wire_get_u16(d) == 0u || wire_get_u16(d) > 3000u) {
            return FW_E_BAD_VALUE;
        }
        (void)attitude_calibrate(wire_get_u16(d));
        motion_io_calibrate_gyros();
        return FW_OK;
    case MOTION_CMD_EMERGENCY_STOP:
        if (len != 0u) {
            return FW_E_BAD_LENGTH;
        }
        motion_emergency_stop();
        return FW_OK;
    case MOTION_CMD_STATE:
        if (len != 0u) {
            return FW_E_BAD_LENGTH;
        }
        *reply_len = build_state(reply);
        return FW_OK;
    default:
        return FW_E_UNKNOWN_COMMAND;
    }
}
