/*
 * cm_storage.h - parameter storage of the Cortex-M platform.
 *
 * The emulated board has no EEPROM, so storage is a block of RAM that survives PARAM_SAVE /
 * PARAM_LOAD within one run but not a reset: the firmware starts on defaults every boot, which
 * is what a board with an erased EEPROM does. Accesses outside the block fail (non-zero).
 * cm_storage_write_protect models the EEPROM's write-protect pin (a jumper on a board): while
 * it is set every write fails and is reported as an ERROR log, since the core's PARAM_SAVE
 * only answers STORAGE_ERROR and the log says why.
 */
#ifndef CM_STORAGE_H
#define CM_STORAGE_H

#include <stddef.h>
#include <stdint.h>

#define CM_STORAGE_SIZE 2048u

/* Non-zero: writes are refused (the PC may set it through the memory commands). */
extern volatile uint8_t cm_storage_write_protect;

void cm_storage_init(void);
int cm_storage_read(uint32_t offset, uint8_t *buf, size_t len);
int cm_storage_write(uint32_t offset, const uint8_t *buf, size_t len);

#endif /* CM_STORAGE_H */
