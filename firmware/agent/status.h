/*
 * status.h - the STATUS record (0xE1): sent periodically and as the reply to STATUS_GET.
 *
 * The period is a parameter (core.status_period_ms, 0 = off); it is applied in whole control
 * cycles, rounded up.
 */
#ifndef STATUS_H
#define STATUS_H

#include <stddef.h>
#include <stdint.h>

#include "fw_errors.h"

#define STATUS_FIELDS 12u
#define STATUS_RECORD_SIZE (STATUS_FIELDS * 4u)

extern uint16_t status_period_ms;

/* The firmware's active module or mode (the humanoid's motion module), 0 = none; the firmware
 * sets it, STATUS reports it. */
extern volatile uint32_t fw_active_module;

/* Reset the period to the default, register core.status_period_ms and the requests
 * STATUS_GET and SET_STATUS_PERIOD (after proto_init). */
void status_init(void);

/* Write the record (STATUS_RECORD_SIZE bytes) into out. */
size_t status_build(uint8_t *out);

/* Round ms up to whole cycles and apply it: FW_OK or FW_E_BAD_VALUE; *applied_ms is the result. */
fw_status_t status_set_period(uint16_t ms, uint16_t *applied_ms);

/* Called once per control cycle: sends the record when the period has elapsed. */
void status_cycle(void);

#endif /* STATUS_H */
