/*
 * cm_main.c - the fw_platform_t of the Cortex-M3 board (QEMU mps2-an385) and its main loop.
 *
 * UART0 carries the PC link; UART1 and UART2 are servo buses 0 and 1, each a half-duplex line
 * (cm_servo_bus.c) over an interrupt-driven UART (cm_uart.c). SysTick raises the 10 ms cycle
 * flag (cm_timer.c) and timer 1 interrupts at the ADC rate, where robot_adc_sample() reads and
 * filters every channel. The ADC is a stub: cm_adc_stub holds the raw value of each channel,
 * and the PC (or a test) sets sensor readings by writing it through the memory commands. The
 * main loop serves the protocol and the bus masters and sleeps in WFI when nothing is due.
 * Under a lockstep host (cm_hil.c) the body's IMU samples replace the stub's values.
 */
#include <stddef.h>
#include <stdint.h>

#include "cm_board.h"
#include "cm_hil.h"
#include "cm_image.h"
#include "cm_irq.h"
#include "cm_storage.h"
#include "cm_timer.h"
#include "cm_uart.h"
#include "cm_vectors.h"
#include "fw_app.h"
#include "fw_config.h"
#include "fw_main.h"
#include "fw_platform.h"
#include "cm_servo_bus.h"
#include "robot.h"
#include "sched.h"

#define CM_PC_BAUD 115200u
#define CM_SERVO_BAUD 1000000u
/* Room for two full stuffed frames each way (a max-size frame is about 2 KB on the wire). */
#define CM_PC_RX_SIZE 4096u
#define CM_PC_TX_SIZE 8192u
#define CM_SERVO_RING_SIZE 512u
#define CM_BUS_COUNT 2u
#define CM_ADC_CHANNELS 8u
/* As the thesis's SH7211 sampled its gyros: the low-pass filter sees every conversion. */
#define CM_ADC_RATE_HZ 4000u

static volatile uint8_t cm_pc_rx_storage[CM_PC_RX_SIZE];
static volatile uint8_t cm_pc_tx_storage[CM_PC_TX_SIZE];
static volatile uint8_t cm_servo_rx_storage[CM_BUS_COUNT][CM_SERVO_RING_SIZE];
static volatile uint8_t cm_servo_tx_storage[CM_BUS_COUNT][CM_SERVO_RING_SIZE];

/* Globals rather than statics so that the workbench can watch the UARTs' and lines' counters. */
enum { CM_UART_PC = 0, CM_UART_SERVO0 = 1, CM_UART_SERVO1 = 2, CM_UART_COUNT = 3 };
/* Ring pointers and indices: protected from PC writes (see FW_PROTECTED). */
cm_uart_t cm_uarts[CM_UART_COUNT] FW_PROTECTED;
cm_servo_bus_t cm_servo_buses[CM_BUS_COUNT] FW_PROTECTED;

/* Share of the cycle period the last control cycle took (1.0 = the whole 10 ms). */
volatile double cm_cycle_load;
/* Cycles whose load exceeded the threshold; the PC sets the threshold to catch slow cycles. */
volatile double cm_load_alarm_threshold = 0.5;
volatile uint32_t cm_load_alarms;
static uint32_t cm_cycle_seen;

/* Raw ADC value per channel; mid-scale of a 10-bit converter means "no rate, level". */
volatile uint16_t cm_adc_stub[CM_ADC_CHANNELS] = {512, 512, 512, 512, 512, 512, 512, 512};

/* Main-loop passes since start: its rate shows how much of the time the loop is free. */
volatile uint32_t cm_loop_passes;

void cm_systick_handler(void)
{
    cm_hil_cycle();
    cm_timer_tick_isr();
}

void cm_uart0_rx_handler(void)
{
    cm_uart_rx_isr(&cm_uarts[CM_UART_PC]);
}

void cm_uart0_tx_handler(void)
{
    cm_uart_tx_isr(&cm_uarts[CM_UART_PC]);
}

void cm_uart1_rx_handler(void)
{
    cm_servo_bus_rx_isr(&cm_servo_buses[0]);
}

void cm_uart1_tx_handler(void)
{
    cm_servo_bus_tx_isr(&cm_servo_buses[0]);
}

void cm_uart2_rx_handler(void)
{
    cm_servo_bus_rx_isr(&cm_servo_buses[1]);
}

void cm_uart2_tx_handler(void)
{
    cm_servo_bus_tx_isr(&cm_servo_buses[1]);
}

void cm_dualtimer_handler(void)
{
    cm_hil_alarm_isr();
}

void cm_timer1_handler(void)
{
    cm_timer_adc_ack();
    cm_hil_adc_sample(cm_adc_stub, CM_ADC_CHANNELS);
    robot_adc_sample();
}

static size_t cm_pc_read(uint8_t *buf, size_t max)
{
    return cm_uart_read(&cm_uarts[CM_UART_PC], buf, max);
}

static size_t cm_pc_write(const uint8_t *buf, size_t n)
{
    return cm_uart_write(&cm_uarts[CM_UART_PC], buf, n);
}

static size_t cm_pc_tx_space(void)
{
    return cm_uart_tx_space(&cm_uarts[CM_UART_PC]);
}

static unsigned cm_bus_count(void)
{
    return CM_BUS_COUNT;
}

static size_t cm_bus_write(unsigned bus, const uint8_t *buf, size_t n)
{
    return bus < CM_BUS_COUNT ? cm_servo_bus_write(&cm_servo_buses[bus], buf, n) : 0;
}

static size_t cm_bus_read(unsigned bus, uint8_t *buf, size_t max)
{
    return bus < CM_BUS_COUNT ? cm_servo_bus_read(&cm_servo_buses[bus], buf, max) : 0;
}

static int cm_bus_busy(unsigned bus)
{
    return bus < CM_BUS_COUNT ? cm_servo_bus_busy(&cm_servo_buses[bus]) : 0;
}

static uint16_t cm_adc_read(unsigned channel)
{
    return channel < CM_ADC_CHANNELS ? cm_adc_stub[channel] : 0;
}

static const fw_platform_t cm_platform = {
    cm_timer_time_us, cm_timer_clock_ns, cm_pc_read,    cm_pc_write,       cm_pc_tx_space,
    cm_storage_read,  cm_storage_write,  cm_irq_lock,   cm_irq_unlock,     cm_image_build_id,
    cm_image_regions, 0, /* every byte of a region is real memory here */
};

static const fw_devices_t cm_devices = {
    cm_bus_count, cm_bus_write, cm_bus_read, cm_bus_busy, cm_adc_read,
};

static const cm_uart_config_t cm_pc_uart_config = {
    CM_UART0_BASE, CM_UART_ROLE_PC_LINK, CM_UART0_RX_IRQ, CM_UART0_TX_IRQ, CM_PC_BAUD,
    cm_pc_rx_storage, CM_PC_RX_SIZE, cm_pc_tx_storage, CM_PC_TX_SIZE,
};

static const cm_uart_config_t cm_servo_uart_configs[CM_BUS_COUNT] = {
    {CM_UART1_BASE, CM_UART_ROLE_SERVO_BUS, CM_UART1_RX_IRQ, CM_UART1_TX_IRQ, CM_SERVO_BAUD,
     cm_servo_rx_storage[0], CM_SERVO_RING_SIZE, cm_servo_tx_storage[0], CM_SERVO_RING_SIZE},
    {CM_UART2_BASE, CM_UART_ROLE_SERVO_BUS, CM_UART2_RX_IRQ, CM_UART2_TX_IRQ, CM_SERVO_BAUD,
     cm_servo_rx_storage[1], CM_SERVO_RING_SIZE, cm_servo_tx_storage[1], CM_SERVO_RING_SIZE},
};

/* After each control cycle: its load as a double (soft-float on this core, as on the SH2). */
static void cm_track_load(void)
{
    uint32_t cycle = sched_stats.cycle_counter;
    if (cycle != cm_cycle_seen) {
        cm_cycle_seen = cycle;
        cm_cycle_load = (double)sched_stats.last_cycle_ns / ((double)FW_CYCLE_PERIOD_US * 1000.0);
        if (cm_cycle_load > cm_load_alarm_threshold) {
            cm_load_alarms++;
        }
    }
}

/*
 * Work the main loop must do now: a due cycle, PC bytes, a servo line to release. Servo bytes
 * are not on the list: their interrupt wakes the loop, and the bus master takes them when it
 * waits for a reply; a stray byte left in the ring outside a reply must not keep the CPU busy.
 */
static int cm_work_pending(void)
{
    unsigned b;
    if (sched_timer_flag || cm_ring_used(&cm_uarts[CM_UART_PC].rx) != 0) {
        return 1;
    }
    for (b = 0; b < CM_BUS_COUNT; b++) {
        if (cm_servo_bus_turning(&cm_servo_buses[b])) {
            return 1;
        }
    }
    return 0;
}

/*
 * Sleep until the next interrupt when there is nothing to do. The check runs with interrupts
 * masked, and WFI still wakes on an interrupt that became pending meanwhile, so no tick or byte
 * can slip in between the check and the sleep. Besides saving power on a board, this lets QEMU
 * run idle time at the host's pace (-icount sleep=on) instead of burning it instruction by
 * instruction, so the emulated 10 ms cycle keeps real time.
 */
static void cm_idle(void)
{
    cm_irq_lock();
    if (!cm_work_pending()) {
        __asm__ volatile("wfi" ::: "memory");
    }
    cm_irq_unlock();
}

void cm_main(void)
{
    unsigned bus;
    cm_irq_lock(); /* no interrupt until every driver and the core are ready */
    cm_storage_init();
    (void)cm_uart_init(&cm_uarts[CM_UART_PC], &cm_pc_uart_config);
    for (bus = 0; bus < CM_BUS_COUNT; bus++) {
        (void)cm_uart_init(&cm_uarts[CM_UART_SERVO0 + bus], &cm_servo_uart_configs[bus]);
        cm_servo_bus_init(&cm_servo_buses[bus], &cm_uarts[CM_UART_SERVO0 + bus], CM_SERVO_BAUD);
    }
    cm_timer_init();
    /* A lockstep host (firmware_bridge.hil) takes over the sensors and servo replies here. */
    cm_hil_attach(&cm_uarts[CM_UART_PC], cm_servo_buses, CM_BUS_COUNT);
    if (fw_init(&cm_platform, &cm_devices) != 0) {
        for (;;) {
            /* The platform table is incomplete: a build error, nothing to run. */
        }
    }
    fw_app_init();
    fw_start();
    /* The ADC interrupt calls into the robot layer: only now that it is set up. */
    cm_timer_adc_start(CM_ADC_RATE_HZ);
    cm_irq_enable(CM_TIMER1_IRQ);
    /* A UART has no connect event; the link counts as up from the start. */
    fw_link_changed(1);
    cm_irq_unlock();
    for (;;) {
        cm_loop_passes++;
        fw_poll();
        /* After fw_poll: a cycle that just ran queued its SYNC_WRITEs; start them at once. */
        robot_bus_poll();
        cm_track_load();
        cm_idle();
    }
}
