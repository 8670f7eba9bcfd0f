/*
 * log.c - formatting and sending of LOG messages (see log.h).
 */
#include "log.h"

#include <stdarg.h>
#include <stdio.h>

#include "fw_config.h"
#include "param.h"
#include "proto.h"
#include "sched.h"
#include "wire.h"

#define LOG_HEADER_SIZE 5u

uint8_t log_level;

static const param_def_t log_level_param = PARAM_U8(
    "core.log_level", log_level, LOG_LEVEL_DEBUG, LOG_LEVEL_OFF, LOG_LEVEL_INFO, 0, "",
    "Lowest priority of log messages sent to the PC: 0 debug, 1 info, 2 warning, 3 error, 4 off");

/* +1 for the NUL vsnprintf always writes; it is not sent. */
static char log_buf[LOG_HEADER_SIZE + FW_LOG_TEXT_MAX + 1u];

static void h_set_log_level(const frame_t *req, proto_reply_t *r)
{
    if (req->dlen != 1u) {
        r->status = FW_E_BAD_LENGTH;
        return;
    }
    r->status = param_set(param_find(log_level_param.name), req->data);
}

static const proto_command_t log_commands[] = {
    {PROTO_CMD_SET_LOG_LEVEL, PROTO_CMD_SET_LOG_LEVEL, PROTO_CAP_LOG, h_set_log_level},
};

void log_init(void)
{
    log_level = LOG_LEVEL_INFO;
    (void)param_register(&log_level_param);
    (void)PROTO_REGISTER_COMMANDS(log_commands);
}

void log_printf(log_level_t level, const char *fmt, ...)
{
    va_list args;
    int n;
    size_t text_len;

    if ((unsigned)level < log_level || level >= LOG_LEVEL_OFF) {
        return;
    }
    log_buf[0] = (char)level;
    wire_put_u32((uint8_t *)&log_buf[1], sched_stats.cycle_counter);
    va_start(args, fmt);
    n = vsnprintf(&log_buf[LOG_HEADER_SIZE], FW_LOG_TEXT_MAX + 1u, fmt, args);
    va_end(args);
    if (n < 0) {
        return; /* an encoding error in the format: nothing sensible to send */
    }
    text_len = (size_t)n > FW_LOG_TEXT_MAX ? FW_LOG_TEXT_MAX : (size_t)n;
    (void)proto_send(PROTO_MSG_LOG, (const uint8_t *)log_buf, LOG_HEADER_SIZE + text_len);
}
