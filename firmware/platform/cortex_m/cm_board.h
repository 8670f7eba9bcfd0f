/*
 * cm_board.h - the mps2-an385 board as the Cortex-M platform sees it: clock, peripheral base
 * addresses, interrupt numbers and the few Cortex-M3 system registers used.
 *
 * Why mps2-an385 rather than lm3s6965evb: it has 4 MB of SRAM instead of 64 KB, and the walk's
 * precomputed trajectory tables plus 1 KB-payload protocol buffers do not fit comfortably in
 * 64 KB. Its UARTs are ARM CMSDK APB UARTs with separate RX and TX interrupt lines, and it has
 * CMSDK APB timers, all clocked from the 25 MHz system clock (QEMU hw/arm/mps2.c).
 *
 * Registers are reached through volatile pointers built from these addresses; only files of
 * this platform include this header.
 */
#ifndef CM_BOARD_H
#define CM_BOARD_H

#include <stdint.h>

#define CM_SYSCLK_HZ 25000000u

#define CM_REG32(addr) (*(volatile uint32_t *)(uintptr_t)(addr))

/* CMSDK APB UART: UART0 is the PC link (first -serial), UART1 servo bus 0 (second), UART2
 * servo bus 1 (third). */
#define CM_UART0_BASE 0x40004000u
#define CM_UART1_BASE 0x40005000u
#define CM_UART2_BASE 0x40006000u
#define CM_UART0_RX_IRQ 0u
#define CM_UART0_TX_IRQ 1u
#define CM_UART1_RX_IRQ 2u
#define CM_UART1_TX_IRQ 3u
#define CM_UART2_RX_IRQ 4u
#define CM_UART2_TX_IRQ 5u

#define CM_UART_DATA 0x00u
#define CM_UART_STATE 0x04u
#define CM_UART_CTRL 0x08u
#define CM_UART_INTSTATUS 0x0Cu /* reads the pending bits; writing 1s clears them */
#define CM_UART_BAUDDIV 0x10u

#define CM_UART_STATE_TXFULL 0x01u
#define CM_UART_STATE_RXFULL 0x02u
#define CM_UART_STATE_TXOVR 0x04u
#define CM_UART_STATE_RXOVR 0x08u
#define CM_UART_CTRL_TXEN 0x01u
#define CM_UART_CTRL_RXEN 0x02u
#define CM_UART_CTRL_TXINTEN 0x04u
#define CM_UART_CTRL_RXINTEN 0x08u
#define CM_UART_INT_TX 0x01u
#define CM_UART_INT_RX 0x02u

/* CMSDK APB timer 0: a free-running down-counter for the clocks; timer 1: the ADC's
 * conversion rate (the board has no ADC; its interrupt samples the stub channels). */
#define CM_TIMER0_BASE 0x40000000u
#define CM_TIMER1_BASE 0x40001000u
#define CM_TIMER1_IRQ 9u
/* CMSDK APB dual timer (both halves on one line): the lockstep run's servo reply clock. */
#define CM_DUALTIMER_IRQ 10u
#define CM_TIMER_CTRL 0x00u
#define CM_TIMER_VALUE 0x04u
#define CM_TIMER_RELOAD 0x08u
#define CM_TIMER_INTSTATUS 0x0Cu /* write 1 to clear */
#define CM_TIMER_CTRL_ENABLE 0x01u
#define CM_TIMER_CTRL_IRQEN 0x08u

/* Cortex-M3 system control space. */
#define CM_SYST_CSR 0xE000E010u
#define CM_SYST_RVR 0xE000E014u
#define CM_SYST_CVR 0xE000E018u
#define CM_SYST_CSR_ENABLE 0x01u
#define CM_SYST_CSR_TICKINT 0x02u
#define CM_SYST_CSR_CLKSOURCE 0x04u /* the processor clock */
#define CM_NVIC_ISER0 0xE000E100u
#define CM_NVIC_ICER0 0xE000E180u
#define CM_NVIC_IPR_BASE 0xE000E400u
#define CM_SCB_VTOR 0xE000ED08u
#define CM_SCB_SHPR3 0xE000ED20u

/* External interrupts wired in the vector table (the an385 has 32). */
#define CM_IRQ_COUNT 32u

#endif /* CM_BOARD_H */
