/*
 * cm_storage.h - parameter storage of the Cortex-M platform.
 *
 * The emulated board has no EEPROM, so storage is a block of RAM that survives PARAM_SAVE /
 * PARAM_LOAD within one run but not a reset: the firmware starts on defaults every boot, which
 * is what a board with an erased EEPROM does. Accesses outside the block fail (non-zero).
 */
#ifndef CM_STORAGE_H
#define CM_STORAGE_H

#include <stddef.h>
#include <stdint.h>

#define CM_STORAGE_SIZE 2048u

void cm_storage_init(void);
int cm_storage_read(uint32_t offset, uint8_t *buf, size_t len);
int cm_storage_write(uint32_t offset, const uint8_t *buf, size_t len);

#endif /* CM_STORAGE_H */
