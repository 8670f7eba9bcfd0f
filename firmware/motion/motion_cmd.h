/*
 * motion_cmd.h - the motion and robot commands of the PC protocol (0x40-0x4F), see the
 * "Motion commands" section of docs/protocol.md.
 */
#ifndef MOTION_CMD_H
#define MOTION_CMD_H

#include <stddef.h>
#include <stdint.h>

#include "fw_errors.h"

#define MOTION_CMD_SELECT 0x40u
#define MOTION_CMD_WALK 0x41u
#define MOTION_CMD_STOP 0x42u
#define MOTION_CMD_SPECIAL_ACTION 0x43u
#define MOTION_CMD_SPECIAL_INFO 0x44u
#define MOTION_CMD_HEAD_PATH 0x45u
#define MOTION_CMD_TORQUE 0x46u
#define MOTION_CMD_CALIBRATE_GYRO 0x47u
#define MOTION_CMD_EMERGENCY_STOP 0x48u
#define MOTION_CMD_STATE 0x49u

#define MOTION_STATE_REPLY_LEN 34u

/* Register the motion commands with the protocol's dispatcher (they set PROTO_CAP_MOTION). */
void motion_cmd_init(void);

/*
 * The handler itself, callable directly by unit tests: the request's DATA in, at most
 * reply_max payload bytes out (*reply_len), the reply's status returned.
 */
fw_status_t motion_cmd_handle(uint8_t cmd, const uint8_t *data, size_t len, uint8_t *reply,
                              size_t reply_max, size_t *reply_len);

#endif /* MOTION_CMD_H */
