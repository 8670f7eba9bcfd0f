/*
 * cm_uart.h - interrupt-driven CMSDK APB UART with receive and transmit rings.
 *
 * As on the thesis's SuperH firmware, nothing in the protocol path waits on the UART: the RX
 * interrupt moves each received byte into the RX ring and the TX interrupt feeds the next byte
 * from the TX ring, so the main loop only ever touches the rings. When the RX ring is full the
 * receive interrupt is masked and the byte stays in the UART (QEMU's UART then holds back the
 * sender), and reading from the ring unmasks it again: a burst larger than the ring is delayed,
 * never lost. The same driver serves the PC link (UART0) and the servo bus (UART1).
 */
#ifndef CM_UART_H
#define CM_UART_H

#include <stddef.h>
#include <stdint.h>

#include "cm_ring.h"

/* What a UART is wired to; kept in the driver state so the workbench shows it by name. */
typedef enum { CM_UART_ROLE_NONE = 0, CM_UART_ROLE_PC_LINK = 1, CM_UART_ROLE_SERVO_BUS = 2 } cm_uart_role_t;

typedef struct {
    uint32_t base;
    cm_uart_role_t role;
    unsigned rx_irq;
    unsigned tx_irq;
    cm_ring_t rx;
    cm_ring_t tx;
    volatile uint8_t tx_active; /* a byte is in the UART; the TX interrupt will feed the next */
    volatile uint8_t rx_held;   /* RX interrupt masked because the RX ring was full */
    volatile uint32_t rx_bytes;
    volatile uint32_t tx_bytes;
    volatile uint32_t rx_holds;   /* times the RX ring filled up and receive was held back */
    volatile uint32_t rx_overruns; /* bytes the UART itself lost (its RX overrun flag) */
} cm_uart_t;

typedef struct {
    uint32_t base;
    cm_uart_role_t role;
    unsigned rx_irq;
    unsigned tx_irq;
    uint32_t baud;
    volatile uint8_t *rx_storage;
    uint32_t rx_capacity; /* power of two */
    volatile uint8_t *tx_storage;
    uint32_t tx_capacity; /* power of two */
} cm_uart_config_t;

/* Set up the UART and its rings and enable its interrupts: 0, or -1 for a bad ring size. */
int cm_uart_init(cm_uart_t *uart, const cm_uart_config_t *config);

/* Main loop: take up to max received bytes. */
size_t cm_uart_read(cm_uart_t *uart, uint8_t *buf, size_t max);
/* Main loop: queue up to n bytes for sending; returns how many fitted. */
size_t cm_uart_write(cm_uart_t *uart, const uint8_t *buf, size_t n);
/* Bytes cm_uart_write() accepts now. */
size_t cm_uart_tx_space(const cm_uart_t *uart);
/* Non-zero while queued bytes have not all been handed to the UART and sent. */
int cm_uart_tx_busy(const cm_uart_t *uart);

/* RX interrupt body that throws the received bytes away (a half-duplex line's own echo);
 * returns how many. */
uint32_t cm_uart_rx_discard(cm_uart_t *uart);

/* Interrupt handlers' bodies, called from the vector table's handlers. */
void cm_uart_rx_isr(cm_uart_t *uart);
void cm_uart_tx_isr(cm_uart_t *uart);

#endif /* CM_UART_H */
