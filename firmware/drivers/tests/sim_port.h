/*
 * A test double of a half-duplex Dynamixel bus with byte timing: the master's bytes leave at
 * byte_us each, emulated servos parse them and answer after their return delay, one byte per
 * byte_us, exactly as seen on a real 1 Mbaud RS-485 line. Time is a counter the test advances,
 * so every run is deterministic.
 */
#ifndef SIM_PORT_H
#define SIM_PORT_H

#include <stddef.h>
#include <stdint.h>

#include "dxl_bus.h"

#define SIM_MAX_SERVOS 12
#define SIM_RX_CAP 512
#define SIM_LOG_CAP 8192

typedef struct {
    uint8_t id;
    uint8_t present;            /* 0: a servo that is missing or dead */
    uint8_t status_return_level;
    uint8_t corrupt_next;       /* flip a bit in the next reply's checksum */
    uint16_t return_delay_us;
    uint8_t table[DXL_TABLE_SIZE];
    uint32_t packets_seen;
} sim_servo_t;

typedef struct {
    uint32_t now;
    uint16_t byte_us;
    uint16_t max_write;         /* bytes the "UART FIFO" takes per write() call, 0 = all */
    uint32_t tx_busy_until;

    uint8_t log[SIM_LOG_CAP];   /* every byte the master sent, in order */
    size_t log_len;
    uint32_t packet_start_times[256];
    size_t packet_count;

    uint8_t asm_buf[DXL_MAX_PACKET]; /* the instruction packet being received by the servos */
    size_t asm_len;

    uint8_t rx[SIM_RX_CAP];
    uint32_t rx_at[SIM_RX_CAP]; /* arrival times, ascending */
    size_t rx_count;

    sim_servo_t servos[SIM_MAX_SERVOS];
    int servo_count;
} sim_port_t;

void sim_init(sim_port_t *sim, uint32_t start_us);
sim_servo_t *sim_add_servo(sim_port_t *sim, uint8_t id, uint16_t return_delay_us);
dxl_port_t sim_port(sim_port_t *sim);
/* Inject bytes that arrive at the master now (line noise, a late reply). */
void sim_inject(sim_port_t *sim, const uint8_t *bytes, size_t len);
/* Poll the bus every step_us until the clock reaches now + duration_us. */
void sim_run(sim_port_t *sim, dxl_bus_t *bus, uint32_t duration_us, uint32_t step_us);

#endif
