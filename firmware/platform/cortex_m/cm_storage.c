/*
 * cm_storage.c - RAM-backed parameter storage (see cm_storage.h).
 */
#include "cm_storage.h"

#include <string.h>

#include "log.h"

static uint8_t cm_storage_block[CM_STORAGE_SIZE];
volatile uint8_t cm_storage_write_protect;

void cm_storage_init(void)
{
    /* An erased EEPROM reads as 0xFF, so the core finds no valid image and starts on defaults. */
    memset(cm_storage_block, 0xFF, sizeof cm_storage_block);
    cm_storage_write_protect = 0;
}

static int in_block(uint32_t offset, size_t len)
{
    return offset <= CM_STORAGE_SIZE && len <= CM_STORAGE_SIZE - offset;
}

int cm_storage_read(uint32_t offset, uint8_t *buf, size_t len)
{
    if (!in_block(offset, len)) {
        return -1;
    }
    memcpy(buf, &cm_storage_block[offset], len);
    return 0;
}

int cm_storage_write(uint32_t offset, const uint8_t *buf, size_t len)
{
    if (cm_storage_write_protect) {
        log_printf(LOG_LEVEL_ERROR, "storage: write of %lu bytes refused, EEPROM write-protected",
                   (unsigned long)len);
        return -1;
    }
    if (!in_block(offset, len)) {
        log_printf(LOG_LEVEL_ERROR, "storage: %lu bytes at %lu do not fit its %u bytes",
                   (unsigned long)len, (unsigned long)offset, CM_STORAGE_SIZE);
        return -1;
    }
    memcpy(&cm_storage_block[offset], buf, len);
    return 0;
}
