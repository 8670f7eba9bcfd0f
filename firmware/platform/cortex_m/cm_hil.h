/*
 * cm_hil.h - the board's side of a hardware-in-the-loop run under QEMU (firmware_bridge.hil).
 *
 * On a board these hooks cost a call and a flag test: nothing happens unless a host set
 * cm_hil.enabled through the debugger. In a lockstep run the host keeps a breakpoint on
 * cm_hil_stop(): the board calls it at boot, at every SysTick (a cycle boundary), when the ADC
 * interrupt finds no body sample queued, and when a servo line is released after a packet, so
 * the guest stops at those exact instructions and the host can answer while QEMU's clock stands
 * still. The host writes its answers into cm_hil (fixed layout below, mirrored in
 * firmware_bridge/hil/layout.py): IMU samples for the ADC, servo reply bytes with the timer-0
 * value at which the last of them is complete on the wire (the dual timer then delivers them
 * into the servo UART's receive ring), and PC-link bytes taken into the PC UART's ring.
 */
#ifndef CM_HIL_H
#define CM_HIL_H

#include <stdint.h>

#include "cm_servo_bus.h"
#include "cm_uart.h"

#define CM_HIL_MAGIC 0x4C494821u /* "!HIL" little-endian */
#define CM_HIL_ADC_QUEUE 16u
#define CM_HIL_ADC_CHANNELS 8u
#define CM_HIL_RX_SIZE 128u
#define CM_HIL_PC_SIZE 1024u
#define CM_HIL_BUSES 2u

enum { CM_HIL_HALT_BOOT = 1, CM_HIL_HALT_CYCLE = 2, CM_HIL_HALT_ADC = 3, CM_HIL_HALT_BUS = 4 };

typedef struct {
    uint32_t due_raw;   /* timer-0 value when the last staged byte has fully arrived */
    uint32_t len;       /* bytes staged */
    uint32_t next;      /* the next byte to deliver */
    uint32_t armed;     /* set by the host with new bytes; the board arms the alarm */
    uint8_t bytes[CM_HIL_RX_SIZE];
} cm_hil_rx_t;

typedef struct {
    uint32_t magic;
    uint32_t enabled;
    uint32_t halts;
    uint32_t adc_head;
    uint32_t adc_count;
    uint32_t pc_len;
    uint16_t adc[CM_HIL_ADC_QUEUE][CM_HIL_ADC_CHANNELS];
    cm_hil_rx_t rx[CM_HIL_BUSES];
    uint8_t pc[CM_HIL_PC_SIZE];
} cm_hil_t;

extern volatile cm_hil_t cm_hil;

/* Which UART rings and servo buses the host's bytes go to; then the boot halt. */
void cm_hil_attach(cm_uart_t *pc, cm_servo_bus_t *buses, unsigned count);

/* A stop for the host: cm_hil_stop (the one place its breakpoint stops at, with reason,
 * argument, timer-0 raw value and the bytes the PC UART has sent so far, so the host knows
 * how many to wait for), then the host's answers taken in. */
void cm_hil_stop(uint32_t reason, uint32_t arg, uint32_t raw, uint32_t pc_sent);
void cm_hil_halt(uint32_t reason, uint32_t arg, uint32_t raw);

/* SysTick, before the tick is counted. */
void cm_hil_cycle(void);
/* ADC interrupt: replace the stub's channels by the body's next sample, if a host gives them. */
void cm_hil_adc_sample(volatile uint16_t *channels, unsigned count);
/* A servo line was released after a packet (cm_servo_bus.c). */
void cm_hil_bus_released(const cm_servo_bus_t *bus);
/* The dual timer's interrupt: the next staged reply byte of a bus is complete. */
void cm_hil_alarm_isr(void);

#endif /* CM_HIL_H */
