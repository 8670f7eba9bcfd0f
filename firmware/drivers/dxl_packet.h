/*
 * Dynamixel protocol 1.0 packets: builders for instruction packets and a parser for status
 * packets (Robotis RX-28 / RX-64 servos). Pure functions over caller-owned byte buffers, so the
 * same code serves the bus master, the tests and any tool; no state, no heap, no byte-order
 * assumptions (multi-byte servo values are assembled byte by byte, little-endian on the wire).
 */
#ifndef DXL_PACKET_H
#define DXL_PACKET_H

#include <stddef.h>
#include <stdint.h>

/* Largest packet we build or accept. Protocol 1.0 allows 4 + 255 bytes; 128 holds a SYNC_WRITE
 * of 4 data bytes to 24 servos, enough for the 21-servo robot, and keeps the rings small. */
#ifndef DXL_MAX_PACKET
#define DXL_MAX_PACKET 128u
#endif

#define DXL_ID_BROADCAST 0xFEu
#define DXL_ID_MAX 0xFDu

/* Instructions. */
#define DXL_INST_PING 0x01u
#define DXL_INST_READ 0x02u
#define DXL_INST_WRITE 0x03u
#define DXL_INST_REG_WRITE 0x04u
#define DXL_INST_ACTION 0x05u
#define DXL_INST_RESET 0x06u
#define DXL_INST_SYNC_WRITE 0x83u

/* Error bits of a status packet. */
#define DXL_ERR_VOLTAGE 0x01u
#define DXL_ERR_ANGLE 0x02u
#define DXL_ERR_OVERHEAT 0x04u
#define DXL_ERR_RANGE 0x08u
#define DXL_ERR_CHECKSUM 0x10u
#define DXL_ERR_OVERLOAD 0x20u
#define DXL_ERR_INSTRUCTION 0x40u

/* RX-28 / RX-64 control table addresses used by the firmware. */
#define DXL_ADDR_MODEL 0u
#define DXL_ADDR_ID 3u
#define DXL_ADDR_BAUD 4u
#define DXL_ADDR_RETURN_DELAY 5u
#define DXL_ADDR_STATUS_RETURN 16u
#define DXL_ADDR_TORQUE_ENABLE 24u
#define DXL_ADDR_GOAL_POSITION 30u
#define DXL_ADDR_MOVING_SPEED 32u
#define DXL_ADDR_TORQUE_LIMIT 34u
#define DXL_ADDR_PRESENT_POSITION 36u
#define DXL_ADDR_PRESENT_SPEED 38u
#define DXL_ADDR_PRESENT_LOAD 40u
#define DXL_TABLE_SIZE 50u

/* Bytes of a packet around its parameters: FF FF ID LEN INSTR/ERR ... CHK. */
#define DXL_OVERHEAD 6u

typedef enum {
    DXL_PARSE_OK = 0,
    DXL_PARSE_INCOMPLETE, /* no complete packet yet: wait for more bytes */
    DXL_PARSE_BAD_CHECKSUM,
    DXL_PARSE_BAD_LENGTH /* LEN field impossible (< 2 or beyond DXL_MAX_PACKET) */
} dxl_parse_result_t;

typedef struct {
    uint8_t id;
    uint8_t error;                        /* error bits, DXL_ERR_* */
    uint8_t param_count;
    uint8_t params[DXL_MAX_PACKET - DXL_OVERHEAD];
} dxl_status_t;

/* ~(sum of bytes) & 0xFF over ID, LEN, instruction/error and parameters. */
uint8_t dxl_checksum(const uint8_t *from_id, size_t count);

/* Builders write a complete packet into buf (capacity cap) and return its length, or 0 when the
 * arguments are invalid or the packet would not fit (nothing useful is written then). */
size_t dxl_build(uint8_t *buf, size_t cap, uint8_t id, uint8_t instruction,
                 const uint8_t *params, size_t param_count);
size_t dxl_build_ping(uint8_t *buf, size_t cap, uint8_t id);
size_t dxl_build_read(uint8_t *buf, size_t cap, uint8_t id, uint8_t addr, uint8_t len);
size_t dxl_build_write(uint8_t *buf, size_t cap, uint8_t id, uint8_t addr,
                       const uint8_t *data, size_t len);
size_t dxl_build_reg_write(uint8_t *buf, size_t cap, uint8_t id, uint8_t addr,
                           const uint8_t *data, size_t len);
size_t dxl_build_action(uint8_t *buf, size_t cap);
/* SYNC_WRITE of data_len bytes at addr to count servos: data holds count * data_len bytes,
 * servo i's block at data + i * data_len. */
size_t dxl_build_sync_write(uint8_t *buf, size_t cap, uint8_t addr, uint8_t data_len,
                            const uint8_t *ids, const uint8_t *data, size_t count);

/* Finds the first status packet in buf[0..len). Bytes before an FF FF header are skipped.
 * *consumed is set to the number of bytes the caller may drop: through the end of the packet
 * (OK, bad checksum, bad length) or the garbage before a header still incomplete. */
dxl_parse_result_t dxl_parse_status(const uint8_t *buf, size_t len, dxl_status_t *out,
                                    size_t *consumed);

/* Little-endian 16-bit servo values. */
uint16_t dxl_get_u16(const uint8_t *p);
void dxl_put_u16(uint8_t *p, uint16_t value);

#endif /* DXL_PACKET_H */
