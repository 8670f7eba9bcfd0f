/*
 * cm_servo_bus.h - a half-duplex Dynamixel bus on one interrupt-driven UART of the board.
 *
 * The servos share one wire for both directions. A board drives it through a direction-
 * switched buffer (TX enable on a GPIO, as the thesis's boards did): the line is driven from the
 * first byte written until the last stop bit has left, then released for the servos' replies.
 * The UART's TX interrupt reports only that its holding register is empty, with the last byte
 * still in the shift register, so the line is released one byte time after the final TX
 * interrupt, measured on the free-running timer. While the line is driven the receiver hears
 * nothing but its own echo, so bytes received then are dropped (and counted), never handed to
 * the bus master. The mps2 board has no GPIO for the direction pin; `driving` is where a board
 * would set it.
 */
#ifndef CM_SERVO_BUS_H
#define CM_SERVO_BUS_H

#include <stddef.h>
#include <stdint.h>

#include "cm_uart.h"

typedef struct {
    cm_uart_t *uart;
    uint32_t byte_time_counts;      /* one 10-bit frame in timer-0 counts */
    volatile uint8_t driving;       /* 1 while the master drives the line (the direction pin) */
    volatile uint8_t draining;      /* the UART went idle; the last byte is still on the wire */
    volatile uint32_t idle_raw;     /* timer 0 when the UART's last TX interrupt came */
    volatile uint32_t echo_dropped; /* bytes received while driving: echo or a collision */
    volatile uint32_t turnarounds;  /* times the line was released for a reply */
} cm_servo_bus_t;

/* Bind a bus to an initialised UART running at baud. */
void cm_servo_bus_init(cm_servo_bus_t *bus, cm_uart_t *uart, uint32_t baud);

/* The platform's bus hooks for this bus (main loop). */
size_t cm_servo_bus_write(cm_servo_bus_t *bus, const uint8_t *buf, size_t n);
size_t cm_servo_bus_read(cm_servo_bus_t *bus, uint8_t *buf, size_t max);
int cm_servo_bus_busy(cm_servo_bus_t *bus);

/* Non-zero while the line waits out its last byte: the main loop must not sleep then, since
 * no interrupt marks the end of that wait. */
int cm_servo_bus_turning(const cm_servo_bus_t *bus);

/* The UART's interrupt bodies for a servo UART (instead of cm_uart_*_isr). */
void cm_servo_bus_rx_isr(cm_servo_bus_t *bus);
void cm_servo_bus_tx_isr(cm_servo_bus_t *bus);

/* A byte that arrived on the line by another way than the UART's receiver (cm_hil.c). */
void cm_servo_bus_rx_byte(cm_servo_bus_t *bus, uint8_t byte);

#endif /* CM_SERVO_BUS_H */
