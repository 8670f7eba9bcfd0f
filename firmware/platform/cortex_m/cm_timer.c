/*
 * cm_timer.c - SysTick tick and timer-0 clocks (see cm_timer.h).
 *
 * Timer 0 counts down from 0xFFFFFFFF and wraps every 171 s; the clocks keep a 64-bit total
 * of elapsed counts, updated on every reading (the main loop reads at least once per pass, far
 * more often than once per wrap), so time_us does not jump when the counter wraps.
 */
#include "cm_timer.h"

#include "cm_board.h"
#include "fw_config.h"
#include "sched.h"

#define CM_TIMER_NS_PER_COUNT (1000000000u / CM_SYSCLK_HZ)
#define CM_TIMER_COUNTS_PER_US (CM_SYSCLK_HZ / 1000000u)

static uint32_t cm_timer_last_raw;
static uint64_t cm_timer_total_counts;
static volatile uint32_t cm_timer_tick_count;

void cm_timer_init(void)
{
    cm_timer_last_raw = 0xFFFFFFFFu;
    cm_timer_total_counts = 0;
    cm_timer_tick_count = 0;

    CM_REG32(CM_TIMER0_BASE + CM_TIMER_CTRL) = 0;
    CM_REG32(CM_TIMER0_BASE + CM_TIMER_RELOAD) = 0xFFFFFFFFu;
    CM_REG32(CM_TIMER0_BASE + CM_TIMER_VALUE) = 0xFFFFFFFFu;
    CM_REG32(CM_TIMER0_BASE + CM_TIMER_CTRL) = CM_TIMER_CTRL_ENABLE;

    CM_REG32(CM_SYST_CSR) = 0;
    CM_REG32(CM_SYST_RVR) = (CM_SYSCLK_HZ / 1000000u) * FW_CYCLE_PERIOD_US - 1u;
    CM_REG32(CM_SYST_CVR) = 0;
    CM_REG32(CM_SYST_CSR) = CM_SYST_CSR_ENABLE | CM_SYST_CSR_TICKINT | CM_SYST_CSR_CLKSOURCE;
}

/* Counts elapsed since start; the down-counter's difference is taken modulo 2^32. */
static uint64_t cm_timer_counts(void)
{
    uint32_t raw = CM_REG32(CM_TIMER0_BASE + CM_TIMER_VALUE);
    cm_timer_total_counts += (uint32_t)(cm_timer_last_raw - raw);
    cm_timer_last_raw = raw;
    return cm_timer_total_counts;
}

uint32_t cm_timer_time_us(void)
{
    return (uint32_t)(cm_timer_counts() / CM_TIMER_COUNTS_PER_US);
}

uint32_t cm_timer_clock_ns(void)
{
    /* Multiplying modulo 2^32 keeps differences right across the wrap of the result. */
    return (uint32_t)cm_timer_counts() * CM_TIMER_NS_PER_COUNT;
}

uint32_t cm_timer_raw(void)
{
    return CM_REG32(CM_TIMER0_BASE + CM_TIMER_VALUE);
}

void cm_timer_adc_start(uint32_t hz)
{
    uint32_t reload = hz != 0 ? CM_SYSCLK_HZ / hz - 1u : CM_SYSCLK_HZ - 1u;
    CM_REG32(CM_TIMER1_BASE + CM_TIMER_CTRL) = 0;
    CM_REG32(CM_TIMER1_BASE + CM_TIMER_RELOAD) = reload;
    CM_REG32(CM_TIMER1_BASE + CM_TIMER_VALUE) = reload;
    CM_REG32(CM_TIMER1_BASE + CM_TIMER_INTSTATUS) = 1u;
    CM_REG32(CM_TIMER1_BASE + CM_TIMER_CTRL) = CM_TIMER_CTRL_ENABLE | CM_TIMER_CTRL_IRQEN;
}

void cm_timer_adc_ack(void)
{
    CM_REG32(CM_TIMER1_BASE + CM_TIMER_INTSTATUS) = 1u;
}

uint32_t cm_timer_ticks(void)
{
    return cm_timer_tick_count;
}

void cm_timer_tick_isr(void)
{
    cm_timer_tick_count++;
    sched_timer_tick();
}
