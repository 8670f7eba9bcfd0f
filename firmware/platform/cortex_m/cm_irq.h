/*
 * cm_irq.h - interrupt masking and NVIC set-up for the Cortex-M platform.
 *
 * cm_irq_lock()/cm_irq_unlock() nest, so a driver may lock inside a section the core already
 * locked (a masked write, say) without unmasking interrupts too early.
 */
#ifndef CM_IRQ_H
#define CM_IRQ_H

void cm_irq_lock(void);
void cm_irq_unlock(void);

/* Enable or disable one external interrupt line in the NVIC. */
void cm_irq_enable(unsigned irq);
void cm_irq_disable(unsigned irq);

/* Sleep until the next interrupt (WFI); returns after the handler has run. */
void cm_irq_wait(void);

#endif /* CM_IRQ_H */
