/*
 * cm_uart.c - the interrupt-driven CMSDK UART (see cm_uart.h).
 *
 * The CMSDK UART's interrupt bits are level-triggered and cleared by writing them back. Both
 * handlers clear their bit *before* touching DATA: a byte that arrives, or a transmission that
 * completes, after the clear sets the bit again and the handler runs once more, whereas
 * clearing afterwards could wipe that event out and stall the line for good.
 */
#include "cm_uart.h"

#include "cm_board.h"
#include "cm_irq.h"

#define UART_REG(u, off) CM_REG32((u)->base + (off))

int cm_uart_init(cm_uart_t *uart, const cm_uart_config_t *config)
{
    uint32_t div;
    uart->base = config->base;
    uart->role = config->role;
    uart->rx_irq = config->rx_irq;
    uart->tx_irq = config->tx_irq;
    uart->tx_active = 0;
    uart->rx_held = 0;
    uart->rx_bytes = 0;
    uart->tx_bytes = 0;
    uart->rx_holds = 0;
    uart->rx_overruns = 0;
    if (cm_ring_init(&uart->rx, config->rx_storage, config->rx_capacity) != 0 ||
        cm_ring_init(&uart->tx, config->tx_storage, config->tx_capacity) != 0) {
        return -1;
    }
    div = config->baud != 0 ? CM_SYSCLK_HZ / config->baud : 16u;
    if (div < 16u) {
        div = 16u; /* the CMSDK UART does not run with a divider below 16 */
    }
    UART_REG(uart, CM_UART_CTRL) = 0;
    UART_REG(uart, CM_UART_BAUDDIV) = div;
    UART_REG(uart, CM_UART_INTSTATUS) = CM_UART_INT_TX | CM_UART_INT_RX;
    UART_REG(uart, CM_UART_CTRL) =
        CM_UART_CTRL_TXEN | CM_UART_CTRL_RXEN | CM_UART_CTRL_TXINTEN | CM_UART_CTRL_RXINTEN;
    cm_irq_enable(uart->rx_irq);
    cm_irq_enable(uart->tx_irq);
    return 0;
}

/* Move bytes from the UART into the RX ring until it is empty or the ring is full. */
static void rx_drain(cm_uart_t *uart)
{
    for (;;) {
        uint32_t state = UART_REG(uart, CM_UART_STATE);
        if (state & CM_UART_STATE_RXOVR) {
            uart->rx_overruns++;
            UART_REG(uart, CM_UART_STATE) = CM_UART_STATE_RXOVR; /* write 1 to clear */
        }
        if (!(state & CM_UART_STATE_RXFULL)) {
            return;
        }
        if (cm_ring_space(&uart->rx) == 0) {
            /* Leave the byte in the UART: it holds back the sender until we read on. */
            UART_REG(uart, CM_UART_CTRL) &= ~CM_UART_CTRL_RXINTEN;
            uart->rx_held = 1;
            uart->rx_holds++;
            return;
        }
        (void)cm_ring_put_byte(&uart->rx, (uint8_t)UART_REG(uart, CM_UART_DATA));
        uart->rx_bytes++;
    }
}

void cm_uart_rx_isr(cm_uart_t *uart)
{
    UART_REG(uart, CM_UART_INTSTATUS) = CM_UART_INT_RX;
    rx_drain(uart);
}

uint32_t cm_uart_rx_discard(cm_uart_t *uart)
{
    uint32_t dropped = 0;
    UART_REG(uart, CM_UART_INTSTATUS) = CM_UART_INT_RX;
    while (UART_REG(uart, CM_UART_STATE) & CM_UART_STATE_RXFULL) {
        (void)UART_REG(uart, CM_UART_DATA);
        dropped++;
    }
    return dropped;
}

/* Hand the next queued byte to the UART, or note that the line went idle. */
static void tx_next(cm_uart_t *uart)
{
    uint8_t byte;
    if (!(UART_REG(uart, CM_UART_STATE) & CM_UART_STATE_TXFULL) &&
        cm_ring_get_byte(&uart->tx, &byte)) {
        uart->tx_active = 1;
        UART_REG(uart, CM_UART_DATA) = byte;
        /* Counted once written: an interrupt in between (a lockstep stop) never reports a
         * byte the UART has not been given yet. */
        uart->tx_bytes++;
    } else if (!(UART_REG(uart, CM_UART_STATE) & CM_UART_STATE_TXFULL)) {
        uart->tx_active = 0;
    }
}

void cm_uart_tx_isr(cm_uart_t *uart)
{
    UART_REG(uart, CM_UART_INTSTATUS) = CM_UART_INT_TX;
    tx_next(uart);
}

size_t cm_uart_read(cm_uart_t *uart, uint8_t *buf, size_t max)
{
    size_t n = cm_ring_get(&uart->rx, buf, max);
    if (uart->rx_held && cm_ring_space(&uart->rx) > 0) {
        /* The held byte raised its interrupt long ago, so unmasking alone might not fire. */
        cm_irq_lock();
        uart->rx_held = 0;
        UART_REG(uart, CM_UART_CTRL) |= CM_UART_CTRL_RXINTEN;
        rx_drain(uart);
        cm_irq_unlock();
    }
    return n;
}

size_t cm_uart_write(cm_uart_t *uart, const uint8_t *buf, size_t n)
{
    size_t queued = cm_ring_put(&uart->tx, buf, n);
    if (queued > 0) {
        cm_irq_lock();
        if (!uart->tx_active) {
            tx_next(uart); /* the TX interrupt only fires after a byte went out: start one */
        }
        cm_irq_unlock();
    }
    return queued;
}

size_t cm_uart_tx_space(const cm_uart_t *uart)
{
    return cm_ring_space(&uart->tx);
}

int cm_uart_tx_busy(const cm_uart_t *uart)
{
    return uart->tx_active || cm_ring_used(&uart->tx) != 0;
}
