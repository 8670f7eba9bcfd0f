/*
 * Non-blocking Dynamixel protocol 1.0 bus master, one dxl_bus_t per half-duplex bus.
 *
 * As in the Darmstadt Dribblers firmware: outgoing packets wait in ring buffers and each one
 * says whether a status reply follows and how long it is. The control ring (goal positions,
 * configuration) is always served first; the query ring (status reads) fills whatever bus time
 * is left, and when it runs dry the master can poll the registered servos round-robin by
 * itself. A reply that does not come within its timeout is counted against the servo and the
 * bus moves on, so a silent or missing servo cannot stall it. Nothing blocks: dxl_poll() does
 * the next step that is due and returns; call it from the main loop or a UART interrupt.
 *
 * The hardware is reached only through dxl_port_t. The port owns the line direction: it drives
 * the bus while transmitting, switches to receive once the last stop bit has left (reported by
 * tx_complete) and does not hand the master its own echo.
 */
#ifndef DXL_BUS_H
#define DXL_BUS_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "dxl_packet.h"

#ifndef DXL_CONTROL_QUEUE_LEN
#define DXL_CONTROL_QUEUE_LEN 8u
#endif
#ifndef DXL_QUERY_QUEUE_LEN
#define DXL_QUERY_QUEUE_LEN 8u
#endif
#ifndef DXL_MAX_SERVOS
#define DXL_MAX_SERVOS 16u
#endif

typedef struct {
    void *ctx;
    /* Start sending (or queue for sending) up to len bytes; returns how many were taken. */
    uint16_t (*write)(void *ctx, const uint8_t *data, uint16_t len);
    /* Move up to cap received bytes into buf; returns how many. */
    uint16_t (*read)(void *ctx, uint8_t *buf, uint16_t cap);
    /* True once every byte handed to write() has fully left the line. */
    bool (*tx_complete)(void *ctx);
    /* Free-running microsecond clock; wraps at 2^32. */
    uint32_t (*now_us)(void *ctx);
} dxl_port_t;

typedef struct {
    uint8_t bytes[DXL_MAX_PACKET];
    uint8_t len;
    uint8_t id;          /* servo addressed, DXL_ID_BROADCAST for none in particular */
    uint8_t reply_len;   /* length of the expected status packet in bytes, 0 = no reply */
    uint8_t read_addr;   /* for READ: the table address the reply's parameters start at */
} dxl_packet_t;

typedef struct {
    dxl_packet_t items[DXL_CONTROL_QUEUE_LEN > DXL_QUERY_QUEUE_LEN ? DXL_CONTROL_QUEUE_LEN
                                                                   : DXL_QUERY_QUEUE_LEN];
    uint8_t capacity;
    uint8_t head; /* next to send */
    uint8_t count;
} dxl_ring_t;

/* What the master knows about one servo; the workbench watches these. */
typedef struct {
    uint8_t id;
    uint8_t seen;              /* 1 once it has answered */
    uint8_t last_error;        /* error bits of its last status packet */
    uint8_t error_bits_seen;   /* every error bit it ever reported */
    uint16_t present_position; /* 0..1023, 0.29 degree steps */
    uint16_t present_speed;    /* raw: bit 10 is the direction */
    uint16_t present_load;     /* raw: bit 10 is the direction */
    uint32_t replies;
    uint32_t timeouts;
    uint32_t corrupt;          /* replies with a bad checksum, length or wrong ID */
    uint32_t last_reply_us;
    uint8_t table[DXL_TABLE_SIZE]; /* mirror of every control-table byte read back */
} dxl_servo_t;

typedef struct {
    uint32_t control_sent;
    uint32_t queries_sent;
    uint32_t queries_answered;
    uint32_t replies;          /* every good status packet, control or query */
    uint32_t timeouts;
    uint32_t corrupt;
    uint32_t queue_full;       /* packets refused because their ring was full */
    uint32_t stray_bytes;      /* bytes received while no reply was expected */
} dxl_counters_t;

typedef enum { DXL_STATE_IDLE = 0, DXL_STATE_TX, DXL_STATE_RX } dxl_state_t;

typedef struct {
    uint8_t status_return_level; /* of the servos on this bus: 0 PING, 1 +READ, 2 all */
    uint16_t byte_time_us;       /* 10 at 1 Mbaud */
    uint16_t reply_timeout_us;   /* allowed for return delay and jitter, on top of the bytes */
} dxl_config_t;

typedef struct {
    dxl_port_t port;
    dxl_config_t config;
    dxl_ring_t control;
    dxl_ring_t query;
    dxl_servo_t servos[DXL_MAX_SERVOS];
    uint8_t servo_count;

    /* Round-robin polling when the query ring is empty. */
    uint8_t autopoll_enabled;
    uint8_t autopoll_addr;
    uint8_t autopoll_len;
    uint8_t autopoll_next;

    /* The packet on the wire. */
    dxl_state_t state;
    dxl_packet_t current;
    uint8_t current_is_query;
    uint8_t tx_done_bytes;
    uint32_t rx_started_us;
    uint32_t rx_deadline_us;   /* relative to rx_started_us */
    uint8_t rx_buf[DXL_MAX_PACKET];
    uint8_t rx_len;

    dxl_counters_t total;
    dxl_counters_t this_cycle;
    dxl_counters_t last_cycle; /* the counts of the previous complete cycle */
} dxl_bus_t;

/* Defaults for a bus of RX servos at 1 Mbaud answering READs only. */
dxl_config_t dxl_default_config(void);

void dxl_bus_init(dxl_bus_t *bus, const dxl_port_t *port, const dxl_config_t *config);
/* Registers a servo; returns its index or -1 (bad ID, duplicate, table full). */
int dxl_bus_add_servo(dxl_bus_t *bus, uint8_t id);
dxl_servo_t *dxl_bus_servo(dxl_bus_t *bus, uint8_t id);

/* Fills in reply_len for a built packet from its instruction and the bus's return level. */
bool dxl_packet_from_bytes(const dxl_bus_t *bus, dxl_packet_t *pkt, const uint8_t *bytes,
                           size_t len);

/* Queue a complete packet; false if it is malformed or the ring is full (counted). */
bool dxl_queue_control(dxl_bus_t *bus, const dxl_packet_t *pkt);
bool dxl_queue_query(dxl_bus_t *bus, const dxl_packet_t *pkt);

/* Convenience: build and queue. */
bool dxl_control_sync_write(dxl_bus_t *bus, uint8_t addr, uint8_t data_len, const uint8_t *ids,
                            const uint8_t *data, size_t count);
bool dxl_control_write(dxl_bus_t *bus, uint8_t id, uint8_t addr, const uint8_t *data,
                       size_t len);
bool dxl_query_read(dxl_bus_t *bus, uint8_t id, uint8_t addr, uint8_t len);
bool dxl_query_ping(dxl_bus_t *bus, uint8_t id);

/* Poll every registered servo in turn, reading len bytes at addr, whenever both rings are
 * empty. len 0 disables. */
void dxl_bus_set_autopoll(dxl_bus_t *bus, uint8_t addr, uint8_t len);

/* Advance the bus: finish, time out or start a transfer. Never blocks. */
void dxl_poll(dxl_bus_t *bus);

/* Call at the start of each control cycle: this_cycle moves to last_cycle. */
void dxl_cycle_begin(dxl_bus_t *bus);

bool dxl_bus_idle(const dxl_bus_t *bus);

#endif /* DXL_BUS_H */
