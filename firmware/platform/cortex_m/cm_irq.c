/*
 * cm_irq.c - PRIMASK-based interrupt lock and NVIC access (see cm_irq.h).
 *
 * The nesting depth lives here rather than saving PRIMASK per call because the core's
 * irq_lock/irq_unlock hooks carry no state between the two calls.
 */
#include "cm_irq.h"

#include <stdint.h>

#include "cm_board.h"
#include "fw_platform.h"

/* Protected (FW_PROTECTED): a PC write here, made under the lock, would keep interrupts off. */
static volatile uint32_t cm_irq_depth FW_PROTECTED;

void cm_irq_lock(void)
{
    __asm__ volatile("cpsid i" ::: "memory");
    cm_irq_depth++;
}

void cm_irq_unlock(void)
{
    if (cm_irq_depth == 0) {
        return; /* unbalanced unlock: keep interrupts as they are rather than underflow */
    }
    cm_irq_depth--;
    if (cm_irq_depth == 0) {
        __asm__ volatile("cpsie i" ::: "memory");
    }
}

void cm_irq_enable(unsigned irq)
{
    if (irq < CM_IRQ_COUNT) {
        CM_REG32(CM_NVIC_ISER0) = 1u << irq;
    }
}

void cm_irq_disable(unsigned irq)
{
    if (irq < CM_IRQ_COUNT) {
        CM_REG32(CM_NVIC_ICER0) = 1u << irq;
    }
}

void cm_irq_wait(void)
{
    /* dsb first so that pending stores (a UART write) are done before the core sleeps. */
    __asm__ volatile("dsb\n\twfi" ::: "memory");
}
