/*
 * cm_timer.h - the control-cycle tick and the clocks of the Cortex-M platform.
 *
 * SysTick interrupts every FW_CYCLE_PERIOD_US and raises the core's cycle flag. CMSDK timer 0
 * runs freely at the 25 MHz system clock (40 ns per count) and gives both the microsecond
 * time and the nanosecond clock that times each cycle. Under QEMU with -icount shift=0 one
 * instruction takes one nanosecond of virtual time, so a cycle's measured time in ns is its
 * instruction count (to within one 40 ns count).
 */
#ifndef CM_TIMER_H
#define CM_TIMER_H

#include <stdint.h>

/* Start the free-running clock and the periodic tick. */
void cm_timer_init(void);

/* Main loop only: they extend the 32-bit hardware counter in software. */
uint32_t cm_timer_time_us(void);
uint32_t cm_timer_clock_ns(void);

/* Timer 0's raw down-counter (25 MHz); safe in interrupts. Counts elapsed from a to b are
 * (uint32_t)(a - b). */
uint32_t cm_timer_raw(void);

/* Timer 1 interrupting at hz (the ADC's conversion rate), and its handler's acknowledgement. */
void cm_timer_adc_start(uint32_t hz);
void cm_timer_adc_ack(void);

/* SysTick ticks since start (ISR-maintained). */
uint32_t cm_timer_ticks(void);

/* The SysTick handler's body. */
void cm_timer_tick_isr(void);

#endif /* CM_TIMER_H */
