/*
 * cm_startup.c - vector table and reset path of the Cortex-M3 image.
 *
 * The reset handler copies .data from its load address in flash to RAM and zeroes .bss, then
 * enters cm_main(); no C library start-up runs (there are no constructors and no heap). Faults
 * and unexpected interrupts stop in a loop that a debugger can see: cm_fault_vector holds the
 * active exception number (IPSR), readable over the GDB-remote link.
 */
#include <stdint.h>

#include "cm_board.h"
#include "cm_vectors.h"

typedef void (*cm_vector_t)(void);

extern uint32_t __cm_stack_top[];
extern uint32_t __cm_data_start[];
extern uint32_t __cm_data_end[];
extern const uint32_t __cm_data_load[];
extern uint32_t __cm_bss_start[];
extern uint32_t __cm_bss_end[];

/* Exception number of the fault that stopped the firmware, 0 while it runs. */
volatile uint32_t cm_fault_vector;

static void cm_fault_handler(void)
{
    uint32_t ipsr;
    __asm__ volatile("mrs %0, ipsr" : "=r"(ipsr));
    cm_fault_vector = ipsr;
    for (;;) {
        /* Stay here: resetting would hide the fault from the person debugging it. */
    }
}

/*
 * An image defines the handlers of the devices it uses; the others default to the fault loop
 * (an interrupt nobody enabled is a bug worth stopping at). Weak aliases keep this file free of
 * any knowledge of which image it is linked into.
 */
#define CM_DEFAULT_HANDLER(name) void name(void) __attribute__((weak, alias("cm_fault_handler")))
CM_DEFAULT_HANDLER(cm_systick_handler);
CM_DEFAULT_HANDLER(cm_uart0_rx_handler);
CM_DEFAULT_HANDLER(cm_uart0_tx_handler);
CM_DEFAULT_HANDLER(cm_uart1_rx_handler);
CM_DEFAULT_HANDLER(cm_uart1_tx_handler);
CM_DEFAULT_HANDLER(cm_uart2_rx_handler);
CM_DEFAULT_HANDLER(cm_uart2_tx_handler);
CM_DEFAULT_HANDLER(cm_timer1_handler);
CM_DEFAULT_HANDLER(cm_dualtimer_handler);

void cm_reset_handler(void)
{
    uint32_t *dst = __cm_data_start;
    const uint32_t *src = __cm_data_load;
    while (dst < __cm_data_end) {
        *dst++ = *src++;
    }
    for (dst = __cm_bss_start; dst < __cm_bss_end; dst++) {
        *dst = 0;
    }
    cm_main();
    cm_fault_handler(); /* cm_main never returns; if it did, stop where it can be seen */
}

#define CM_SYSTEM_VECTORS 16u

__attribute__((section(".isr_vector"), used))
const cm_vector_t cm_vector_table[CM_SYSTEM_VECTORS + CM_IRQ_COUNT] = {
    (cm_vector_t)(uintptr_t)__cm_stack_top,
    cm_reset_handler,
    cm_fault_handler, /* NMI */
    cm_fault_handler, /* HardFault */
    cm_fault_handler, /* MemManage */
    cm_fault_handler, /* BusFault */
    cm_fault_handler, /* UsageFault */
    0, 0, 0, 0,
    cm_fault_handler, /* SVCall */
    cm_fault_handler, /* DebugMonitor */
    0,
    cm_fault_handler, /* PendSV */
    cm_systick_handler,
    /* External interrupts of the mps2-an385 (QEMU hw/arm/mps2.c). */
    [CM_SYSTEM_VECTORS + CM_UART0_RX_IRQ] = cm_uart0_rx_handler,
    [CM_SYSTEM_VECTORS + CM_UART0_TX_IRQ] = cm_uart0_tx_handler,
    [CM_SYSTEM_VECTORS + CM_UART1_RX_IRQ] = cm_uart1_rx_handler,
    [CM_SYSTEM_VECTORS + CM_UART1_TX_IRQ] = cm_uart1_tx_handler,
    [CM_SYSTEM_VECTORS + CM_UART2_RX_IRQ] = cm_uart2_rx_handler,
    [CM_SYSTEM_VECTORS + CM_UART2_TX_IRQ] = cm_uart2_tx_handler,
    [CM_SYSTEM_VECTORS + CM_TIMER1_IRQ] = cm_timer1_handler,
    [CM_SYSTEM_VECTORS + CM_DUALTIMER_IRQ] = cm_dualtimer_handler,
};
