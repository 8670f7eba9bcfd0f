/*
 * proto.h - the PC protocol (docs/protocol.md, version 1): request dispatch, replies,
 * unsolicited messages, sequence numbers and link counters.
 *
 * Received bytes go through the frame decoder; every good frame is answered exactly once
 * (a reply or an error reply). Frames the decoder drops are reported with FRAME_ERROR, at most
 * once per control cycle so a noisy line cannot flood the link with error reports.
 *
 * The protocol itself answers only HELLO; every other request is served by a module that
 * registered a table of commands (memory, parameters, log, status, streaming here, the motion
 * commands from the humanoid's side), so this layer depends on none of them.
 */
#ifndef PROTO_H
#define PROTO_H

#include <stddef.h>
#include <stdint.h>

#include "frame.h"
#include "fw_errors.h"
#include "fw_platform.h"

#define PROTO_VERSION 1u

/* Requests (PC -> firmware). */
#define PROTO_CMD_HELLO 0x01u
#define PROTO_CMD_READ_MEM 0x02u
#define PROTO_CMD_WRITE_MEM 0x03u
#define PROTO_CMD_READ_MANY 0x04u
#define PROTO_CMD_MASKED_WRITE 0x05u
#define PROTO_CMD_STATUS_GET 0x06u
#define PROTO_CMD_MEM_REGIONS 0x07u
#define PROTO_CMD_PARAM_COUNT 0x10u
#define PROTO_CMD_PARAM_INFO 0x11u
#define PROTO_CMD_PARAM_GET 0x12u
#define PROTO_CMD_PARAM_SET 0x13u
#define PROTO_CMD_PARAM_SAVE 0x14u
#define PROTO_CMD_PARAM_LOAD 0x15u
#define PROTO_CMD_PARAM_DEFAULTS 0x16u
#define PROTO_CMD_SET_LOG_LEVEL 0x20u
#define PROTO_CMD_SET_STATUS_PERIOD 0x21u
#define PROTO_CMD_STREAM_CONFIG 0x30u /* 0x30-0x3F: streaming, see stream.h */
#define PROTO_CMD_STREAM_START 0x31u
#define PROTO_CMD_STREAM_STOP 0x32u
#define PROTO_CMD_STREAM_INFO 0x33u
#define PROTO_CMD_EXT_FIRST 0x40u /* 0x40-0x5F: the firmware's own commands (motion, robot) */
#define PROTO_CMD_REQUEST_LAST 0x5Fu

#define PROTO_REPLY_FLAG 0x80u
#define PROTO_CMD_ERROR 0xFFu

/* Unsolicited messages (firmware -> PC). */
#define PROTO_MSG_LOG 0xE0u
#define PROTO_MSG_STATUS 0xE1u
#define PROTO_MSG_STREAM_DATA 0xE2u
#define PROTO_MSG_FRAME_ERROR 0xE3u

/* Capability bits of HELLO. */
#define PROTO_CAP_MEMORY 0x001u
#define PROTO_CAP_READ_MANY 0x002u
#define PROTO_CAP_MASKED_WRITE 0x004u
#define PROTO_CAP_PARAMS 0x008u
#define PROTO_CAP_LOG 0x010u
#define PROTO_CAP_STATUS 0x020u
#define PROTO_CAP_STREAMING 0x040u
#define PROTO_CAP_MOTION 0x080u /* the humanoid's motion commands are registered */

/* Bytes per address on the wire: the target's pointer size. */
#ifndef PROTO_ADDRESS_SIZE
#define PROTO_ADDRESS_SIZE sizeof(void *)
#endif

/* The link's state and counters; a global so the workbench can also read it from memory. */
typedef struct {
    frame_decoder_t decoder;  /* also counts good frames, CRC errors, bad frames, garbage */
    uint8_t tx_seq;           /* SEQ of the next frame sent */
    uint8_t rx_seq_valid;     /* a frame has been received since start or link reset */
    uint8_t last_rx_seq;
    uint8_t frame_error_pending; /* 0 or the status code to report in FRAME_ERROR */
    uint32_t tx_frames;
    uint32_t tx_dropped;
    uint32_t rx_lost_frames;
} proto_link_t;

extern proto_link_t proto_link;

/* Reset the link and forget every registered command table. */
void proto_init(void);

/* Most payload bytes a handler may write (the frame's DATA less REQSEQ and STATUS). */
#define PROTO_REPLY_PAYLOAD_MAX (FW_MAX_PAYLOAD - 2u)

/* Called with after_arg once the reply is queued (a log message must not delay the reply). */
typedef void (*proto_after_reply_t)(uint16_t arg);

/*
 * What a handler produces. The dispatcher starts it as status FW_OK, len 0 and sends the
 * payload only with FW_OK unless payload_on_error is set (READ_MANY's index of a bad range).
 */
typedef struct {
    fw_status_t status;
    size_t len;                      /* payload bytes written */
    uint8_t *payload;                /* room for PROTO_REPLY_PAYLOAD_MAX bytes */
    uint8_t payload_on_error;
    proto_after_reply_t after_reply; /* NULL, or run after the reply is sent */
    uint16_t after_arg;
} proto_reply_t;

/* Check the request completely before changing anything, then fill the reply. */
typedef void (*proto_handler_t)(const frame_t *req, proto_reply_t *reply);

/* One entry of a module's command table: the requests first..last go to handler. */
typedef struct {
    uint8_t first;
    uint8_t last;
    uint32_t caps;            /* PROTO_CAP_* bits HELLO reports while this entry is registered */
    proto_handler_t handler;
} proto_command_t;

/*
 * Add a module's table (kept by pointer, so give it static storage). 0, or -1 if the table is
 * empty or malformed, a range lies outside 0x02..0x5F or overlaps a registered one, or
 * FW_PROTO_TABLES_MAX tables are registered; a refused table adds nothing.
 */
int proto_register_commands(const proto_command_t *table, size_t count);
#define PROTO_REGISTER_COMMANDS(table)                                                          \
    proto_register_commands((table), sizeof(table) / sizeof((table)[0]))

/* Append a u8-length-prefixed string (cut at 255 bytes) at out[pos]; returns the new pos. */
size_t proto_put_text(uint8_t *out, size_t pos, const char *text);

/* A new PC connected (or the old one left): forget its SEQ and any partial frame. */
void proto_link_reset(void);

/* Read and handle the bytes the platform has received: all of them, unless a control cycle
 * falls due meanwhile (then the rest waits for the next poll, after the cycle). */
void proto_poll(void);

/* Once per control cycle: report dropped frames. */
void proto_cycle(void);

/*
 * Send one frame now: 0 if queued whole, -1 if it was dropped (too long, or no room in the
 * TX buffer; counted in tx_dropped). A dropped frame still uses up its SEQ, so the PC sees
 * the gap and counts the frame as lost.
 */
int proto_send(uint8_t cmd, const uint8_t *data, size_t len);

#endif /* PROTO_H */
