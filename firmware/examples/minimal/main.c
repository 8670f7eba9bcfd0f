/*
 * main.c - the smallest complete firmware with the agent: a bare-metal program for QEMU's
 * mps2-an385 (Cortex-M3) that the workbench attaches to over UART0.
 *
 * It registers three parameters, keeps a few variables worth watching (a struct, an array and
 * a sine that moves), logs at several levels, and runs the agent from its main loop. Every
 * board detail comes from the board library (firmware/platform/cortex_m, board.cmake); on an
 * STM32 the same file would differ only in the four UART/timer functions and the three
 * interrupt handlers below (docs/embedding.md).
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>

#include "agent.h"
#include "cm_board.h"
#include "cm_image.h"
#include "cm_irq.h"
#include "cm_storage.h"
#include "cm_timer.h"
#include "cm_uart.h"
#include "cm_vectors.h"
#include "log.h"
#include "param.h"
#include "sched.h"

FW_IDENTITY("minimal", "1.0.0");

#define DEMO_PI 3.14159265f
#define DEMO_HISTORY 16u
#define DEMO_RX_SIZE 1024u  /* powers of two (cm_uart); a request frame is at most ~1 KB */
#define DEMO_TX_SIZE 4096u

/* --- what the workbench watches ------------------------------------------------------------ */

typedef struct {
    uint32_t cycles;       /* control cycles run */
    float phase;           /* of the sine, in turns [0, 1) */
    int16_t last_sample;   /* demo_sine scaled to milli-units */
    uint8_t saturated;     /* 1 while |demo_sine| exceeds demo.limit */
} demo_state_t;

demo_state_t demo_state;
float demo_sine;                        /* amplitude * sin(2 pi phase), moves every cycle */
int16_t demo_history[DEMO_HISTORY];     /* the last samples, newest at demo_state.cycles % 16 */

/*
 * What the agent costs, measured on the board's 25 MHz clock (40 ns resolution; under QEMU with
 * -icount shift=0 one nanosecond is one instruction). A cycle pass's cost less the control
 * cycle's own hooks (sched_stats.last_cycle_ns) is the agent's per-cycle overhead: polling,
 * STATUS when due and the stream samples.
 */
typedef struct {
    uint32_t idle_pass_ns;      /* last agent_service() that ran no cycle (polled bytes only) */
    uint32_t cycle_pass_ns;     /* last agent_service() that ran a cycle */
    uint32_t agent_cycle_ns;    /* cycle_pass_ns less the hooks' time */
    uint32_t max_agent_cycle_ns;
    uint32_t clock_read_ns;     /* what the two clock readings themselves cost, taken off */
} demo_cost_t;

demo_cost_t demo_cost;

/* --- its three tunables, one line each ------------------------------------------------------ */

static float demo_amplitude;
static float demo_frequency_hz;
static uint16_t demo_report_every;

static const param_def_t demo_params[] = {
    PARAM_F32("demo.amplitude", demo_amplitude, 0.0f, 100.0f, 1.0f, PARAM_FLAG_PERSISTENT, "",
              "Amplitude of demo_sine"),
    PARAM_F32("demo.frequency_hz", demo_frequency_hz, 0.01f, 20.0f, 0.5f, PARAM_FLAG_PERSISTENT,
              "Hz", "Frequency of demo_sine"),
    PARAM_U16("demo.report_every", demo_report_every, 1, 10000, 100, PARAM_FLAG_PERSISTENT,
              "cycles", "Cycles between two debug log messages"),
};

/* --- the control cycle: every FW_CYCLE_PERIOD_US, called by the agent's scheduler ----------- */

static float demo_reported_frequency;

static void demo_cycle(void)
{
    uint8_t saturated;
    demo_state.cycles++;
    demo_state.phase += demo_frequency_hz * ((float)FW_CYCLE_PERIOD_US * 1e-6f);
    if (demo_state.phase >= 1.0f) {
        demo_state.phase -= 1.0f;
    }
    demo_sine = demo_amplitude * sinf(2.0f * DEMO_PI * demo_state.phase);
    demo_state.last_sample = (int16_t)(demo_sine * 300.0f);
    demo_history[demo_state.cycles % DEMO_HISTORY] = demo_state.last_sample;

    if (demo_state.cycles % demo_report_every == 0u) {
        log_printf(LOG_LEVEL_DEBUG, "cycle %lu, sine %d/300", (unsigned long)demo_state.cycles,
                   (int)demo_state.last_sample);
    }
    if (demo_frequency_hz != demo_reported_frequency) {
        demo_reported_frequency = demo_frequency_hz;
        log_printf(LOG_LEVEL_INFO, "sine frequency now %d mHz", (int)(demo_frequency_hz * 1000.0f));
    }
    /* demo_state.last_sample is an int16 in 1/300 units: beyond 109 it would wrap. */
    saturated = demo_amplitude > 100.0f * 0.9f;
    if (saturated && !demo_state.saturated) {
        log_printf(LOG_LEVEL_WARNING, "amplitude near the int16 range of demo_history");
    }
    demo_state.saturated = saturated;
}

/* --- the platform: the PC link on UART0, time from the board's timer ------------------------ */

static volatile uint8_t demo_rx_storage[DEMO_RX_SIZE];
static volatile uint8_t demo_tx_storage[DEMO_TX_SIZE];
/* Ring pointers: kept out of reach of the PC's memory writes. */
static cm_uart_t demo_uart FW_PROTECTED;

static const cm_uart_config_t demo_uart_config = {
    CM_UART0_BASE, CM_UART_ROLE_PC_LINK, CM_UART0_RX_IRQ, CM_UART0_TX_IRQ, 115200u,
    demo_rx_storage, DEMO_RX_SIZE, demo_tx_storage, DEMO_TX_SIZE,
};

static size_t demo_pc_read(uint8_t *buf, size_t max)
{
    return cm_uart_read(&demo_uart, buf, max);
}

static size_t demo_pc_write(const uint8_t *buf, size_t n)
{
    return cm_uart_write(&demo_uart, buf, n);
}

static size_t demo_pc_tx_space(void)
{
    return cm_uart_tx_space(&demo_uart);
}

static const fw_platform_t demo_platform = {
    .time_us = cm_timer_time_us,
    .clock_ns = cm_timer_clock_ns,
    .pc_read = demo_pc_read,
    .pc_write = demo_pc_write,
    .pc_tx_space = demo_pc_tx_space,
    .storage_read = cm_storage_read,
    .storage_write = cm_storage_write,
    .irq_lock = cm_irq_lock,
    .irq_unlock = cm_irq_unlock,
    .build_id = cm_image_build_id,
    .mem_regions = cm_image_regions,
};

/* The interrupts this image uses; cm_timer_tick_isr() calls sched_timer_tick(). */
void cm_systick_handler(void)
{
    cm_timer_tick_isr();
}

void cm_uart0_rx_handler(void)
{
    cm_uart_rx_isr(&demo_uart);
}

void cm_uart0_tx_handler(void)
{
    cm_uart_tx_isr(&demo_uart);
}

/* Sleep until an interrupt unless a cycle or PC bytes are already waiting (WFI still wakes on
 * an interrupt that became pending while masked, so nothing slips in between). */
static void demo_idle(void)
{
    cm_irq_lock();
    if (!sched_timer_flag && cm_ring_used(&demo_uart.rx) == 0u) {
        __asm__ volatile("wfi" ::: "memory");
    }
    cm_irq_unlock();
}

void cm_main(void)
{
    cm_irq_lock(); /* no interrupt until the agent is ready */
    cm_storage_init();
    (void)cm_uart_init(&demo_uart, &demo_uart_config);
    cm_timer_init();
    if (agent_init(&demo_platform) != 0) {
        for (;;) {
            /* A required platform hook is missing: a build error. */
        }
    }
    (void)PARAM_REGISTER_TABLE(demo_params);
    (void)sched_add_hook(demo_cycle);
    if (param_load() != FW_OK) {
        log_printf(LOG_LEVEL_INFO, "minimal example started, default parameters");
    }
    {
        uint32_t start = cm_timer_clock_ns();
        demo_cost.clock_read_ns = cm_timer_clock_ns() - start;
    }
    cm_irq_unlock();
    for (;;) {
        uint32_t start = cm_timer_clock_ns();
        int cycle_ran = agent_service(); /* the agent's one call in the main loop */
        uint32_t spent = cm_timer_clock_ns() - start - demo_cost.clock_read_ns;
        if (cycle_ran) {
            demo_cost.cycle_pass_ns = spent;
            demo_cost.agent_cycle_ns = spent - sched_stats.last_cycle_ns;
            if (demo_cost.agent_cycle_ns > demo_cost.max_agent_cycle_ns) {
                demo_cost.max_agent_cycle_ns = demo_cost.agent_cycle_ns;
            }
        } else {
            demo_cost.idle_pass_ns = spent;
        }
        demo_idle();
    }
}
