/*
 * cm_servo_bus.c - half-duplex direction handling of a servo UART (see cm_servo_bus.h).
 *
 * `driving` and `draining` change in the TX interrupt and in the main loop, so the main-loop
 * side looks at and changes them with interrupts held off; the interrupt side only ever moves
 * the line from "UART busy" to "draining", never back.
 */
#include "cm_servo_bus.h"

#include "cm_board.h"
#include "cm_hil.h"
#include "cm_irq.h"
#include "cm_ring.h"
#include "cm_timer.h"

#define CM_SERVO_BITS_PER_BYTE 10u /* start, 8 data, stop */

void cm_servo_bus_init(cm_servo_bus_t *bus, cm_uart_t *uart, uint32_t baud)
{
    bus->uart = uart;
    bus->byte_time_counts =
        baud != 0 ? (CM_SYSCLK_HZ / baud) * CM_SERVO_BITS_PER_BYTE : CM_SYSCLK_HZ / 1000u;
    bus->driving = 0;
    bus->draining = 0;
    bus->idle_raw = 0;
    bus->echo_dropped = 0;
    bus->turnarounds = 0;
}

size_t cm_servo_bus_write(cm_servo_bus_t *bus, const uint8_t *buf, size_t n)
{
    size_t queued;
    if (n == 0) {
        return 0;
    }
    cm_irq_lock();
    /* Take the line before the first byte starts; a write while draining keeps it. */
    bus->driving = 1;
    bus->draining = 0;
    queued = cm_uart_write(bus->uart, buf, n);
    if (queued == 0 && !cm_uart_tx_busy(bus->uart)) {
        bus->driving = 0; /* nothing went out: do not hold the line for nothing */
    }
    cm_irq_unlock();
    return queued;
}

size_t cm_servo_bus_read(cm_servo_bus_t *bus, uint8_t *buf, size_t max)
{
    return cm_uart_read(bus->uart, buf, max);
}

/* Main loop, interrupts held off: release the line once its last byte has had time to leave.
 * Returns 1 when it did. */
static int settle(cm_servo_bus_t *bus)
{
    if (bus->driving && bus->draining &&
        (uint32_t)(bus->idle_raw - cm_timer_raw()) >= bus->byte_time_counts) {
        bus->driving = 0;
        bus->draining = 0;
        bus->turnarounds++;
        return 1;
    }
    return 0;
}

int cm_servo_bus_busy(cm_servo_bus_t *bus)
{
    int busy, released;
    cm_irq_lock();
    released = settle(bus);
    busy = bus->driving;
    cm_irq_unlock();
    if (released) {
        /* Outside the lock: a lockstep stop must not hold the board's interrupts off. */
        cm_hil_bus_released(bus);
    }
    return busy;
}

int cm_servo_bus_turning(const cm_servo_bus_t *bus)
{
    return bus->driving && bus->draining;
}

void cm_servo_bus_rx_isr(cm_servo_bus_t *bus)
{
    if (bus->driving) {
        bus->echo_dropped += cm_uart_rx_discard(bus->uart);
    } else {
        cm_uart_rx_isr(bus->uart);
    }
}

void cm_servo_bus_tx_isr(cm_servo_bus_t *bus)
{
    cm_uart_tx_isr(bus->uart);
    if (bus->driving && !bus->draining && !cm_uart_tx_busy(bus->uart)) {
        bus->idle_raw = cm_timer_raw();
        bus->draining = 1;
    }
}

void cm_servo_bus_rx_byte(cm_servo_bus_t *bus, uint8_t byte)
{
    if (bus->driving) {
        bus->echo_dropped++;
    } else if (!cm_ring_put_byte(&bus->uart->rx, byte)) {
        bus->uart->rx_overruns++;
    }
}
