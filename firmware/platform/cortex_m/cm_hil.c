/*
 * cm_hil.c - hardware-in-the-loop hooks of the board (see cm_hil.h).
 *
 * Servo replies do not come in through the UART's receiver: QEMU moves host bytes into the
 * UART from its I/O thread, at a point of the guest's virtual time that depends on how busy the
 * host is, so a lockstep run could not be repeated. Instead each staged byte enters the servo
 * UART's receive ring from the dual timer's interrupt when the reply's last bit would have
 * arrived, as the UART's RX interrupt would have put them there (and dropped while the line
 * is driven, as the echo is). Requests still leave through the UART transmitter, byte by byte, to the host.
 */
#include "cm_hil.h"

#include <stddef.h>

#include "cm_board.h"
#include "cm_irq.h"
#include "cm_ring.h"
#include "cm_timer.h"

/* CMSDK APB dual timer (SP804-like): timer 1 at +0x00 times bus 0, timer 2 at +0x20 bus 1. */
#define CM_DUALTIMER_BASE 0x40002000u
#define CM_DUALTIMER_STRIDE 0x20u
#define CM_DT_LOAD 0x00u
#define CM_DT_CONTROL 0x08u
#define CM_DT_INTCLR 0x0Cu
#define CM_DT_MIS 0x14u
#define CM_DT_ONESHOT 0x01u
#define CM_DT_32BIT 0x02u
#define CM_DT_INTEN 0x20u
#define CM_DT_ENABLE 0x80u

volatile cm_hil_t cm_hil = {.magic = CM_HIL_MAGIC};

static cm_uart_t *cm_hil_pc;
static cm_servo_bus_t *cm_hil_buses;
static unsigned cm_hil_bus_count;

#define DT_REG(t, off) CM_REG32(CM_DUALTIMER_BASE + (t) * CM_DUALTIMER_STRIDE + (off))

/* Start bus b's alarm for its next byte (interrupts may be on: called with them held off). */
static void arm(unsigned b)
{
    int32_t wait = (int32_t)(cm_timer_raw() - cm_hil.rx[b].due_raw); /* timer 0 counts down */
    DT_REG(b, CM_DT_CONTROL) = 0;
    DT_REG(b, CM_DT_INTCLR) = 1u;
    DT_REG(b, CM_DT_LOAD) = wait > 0 ? (uint32_t)wait : 1u;
    DT_REG(b, CM_DT_CONTROL) = CM_DT_ONESHOT | CM_DT_32BIT | CM_DT_INTEN | CM_DT_ENABLE;
}

/* The host's PC bytes into the PC UART's receive ring, as its RX interrupt would. */
static void take_pc_bytes(void)
{
    uint32_t i, n = cm_hil.pc_len;
    if (cm_hil_pc == NULL || n == 0u) {
        return;
    }
    for (i = 0; i < n && i < CM_HIL_PC_SIZE; i++) {
        if (!cm_ring_put_byte(&cm_hil_pc->rx, cm_hil.pc[i])) {
            cm_hil_pc->rx_overruns++;
        }
    }
    cm_hil.pc_len = 0;
}

/*
 * The host's breakpoint sits on the NOP; it resumes the guest at the BX after it ("c ADDR"),
 * since QEMU's gdbstub would stop on the same breakpoint again if continued in place. The
 * arguments stay in r0-r3 for the host to read. Known flaw (QEMU 7.2, -icount sleep=off):
 * between the breakpoint and the VM's stop QEMU takes the core for idle and warps the clock to
 * the next timer deadline, so each stop costs the firmware up to one ADC period of board time
 * (docs/hil.md); deterministic, but not free. It sits alone on its page of flash (see
 * mps2_an385.ld), since QEMU runs code sharing a page with a breakpoint far slower.
 */
#define CM_HIL_UNUSED __attribute__((unused))
__attribute__((naked, noinline, section(".cm_hil_stop"))) void cm_hil_stop(CM_HIL_UNUSED uint32_t reason,
                                                 CM_HIL_UNUSED uint32_t arg,
                                                 CM_HIL_UNUSED uint32_t raw,
                                                 CM_HIL_UNUSED uint32_t pc_sent)
{
    __asm__ volatile("nop\n\tbx lr\n");
}

void cm_hil_halt(uint32_t reason, uint32_t arg, uint32_t raw)
{
    unsigned b;
    cm_hil_stop(reason, arg, raw, cm_hil_pc != NULL ? cm_hil_pc->tx_bytes : 0u);
    if (!cm_hil.enabled) {
        return;
    }
    cm_irq_lock();
    cm_hil.halts++;
    take_pc_bytes();
    for (b = 0; b < cm_hil_bus_count && b < CM_HIL_BUSES; b++) {
        if (cm_hil.rx[b].armed) {
            cm_hil.rx[b].armed = 0;
            arm(b);
        }
    }
    cm_irq_unlock();
}

void cm_hil_attach(cm_uart_t *pc, cm_servo_bus_t *buses, unsigned count)
{
    cm_hil_pc = pc;
    cm_hil_buses = buses;
    cm_hil_bus_count = count;
    /* A host that wants the loop sets cm_hil.enabled here (after .bss/.data were set up). */
    cm_hil_halt(CM_HIL_HALT_BOOT, 0, cm_timer_raw());
    if (cm_hil.enabled) {
        cm_irq_enable(CM_DUALTIMER_IRQ);
    }
}

void cm_hil_cycle(void)
{
    if (cm_hil.enabled) {
        cm_hil_halt(CM_HIL_HALT_CYCLE, 0, cm_timer_raw());
    }
}

void cm_hil_adc_sample(volatile uint16_t *channels, unsigned count)
{
    unsigned c;
    uint32_t head;
    if (!cm_hil.enabled) {
        return;
    }
    if (cm_hil.adc_count == 0u) {
        cm_hil_halt(CM_HIL_HALT_ADC, 0, cm_timer_raw()); /* the host steps the body */
    }
    if (cm_hil.adc_count == 0u) {
        return; /* no sample given: keep the last */
    }
    head = cm_hil.adc_head % CM_HIL_ADC_QUEUE;
    for (c = 0; c < count && c < CM_HIL_ADC_CHANNELS; c++) {
        channels[c] = cm_hil.adc[head][c];
    }
    cm_hil.adc_head = (head + 1u) % CM_HIL_ADC_QUEUE;
    cm_hil.adc_count--;
}

void cm_hil_bus_released(const cm_servo_bus_t *bus)
{
    if (cm_hil.enabled && cm_hil_buses != NULL) {
        cm_hil_halt(CM_HIL_HALT_BUS, (uint32_t)(bus - cm_hil_buses), cm_timer_raw());
    }
}

void cm_hil_alarm_isr(void)
{
    unsigned b;
    for (b = 0; b < CM_HIL_BUSES; b++) {
        volatile cm_hil_rx_t *rx = &cm_hil.rx[b];
        if (!(DT_REG(b, CM_DT_MIS) & 1u)) {
            continue;
        }
        DT_REG(b, CM_DT_INTCLR) = 1u;
        DT_REG(b, CM_DT_CONTROL) = 0;
        if (b >= cm_hil_bus_count || rx->next >= rx->len) {
            continue;
        }
        /* The whole reply at the moment its last byte is complete: the bus master acts on
         * whole packets only, and one interrupt per reply instead of one per byte keeps QEMU
         * from recompiling a block for every register access of twelve main-loop passes. */
        while (rx->next < rx->len && rx->next < CM_HIL_RX_SIZE) {
            cm_servo_bus_rx_byte(&cm_hil_buses[b], rx->bytes[rx->next]);
            rx->next++;
        }
    }
}
