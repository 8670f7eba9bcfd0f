/*
 * host_storage.h - persistent parameter storage in a file, for the host platforms.
 *
 * The file stands in for the robot's EEPROM: reads past its end fail (an empty EEPROM holds
 * no image), writes extend it. Without a path, every access fails, which the core reports as
 * STORAGE_ERROR.
 */
#ifndef HOST_STORAGE_H
#define HOST_STORAGE_H

#include <stddef.h>
#include <stdint.h>

/* Largest storage offset + length accepted, like an EEPROM's size. */
#define HOST_STORAGE_SIZE 4096u

/* Use this file (copied; NULL or "" = no storage). Returns 0, or -1 if the path is too long. */
int host_storage_set_path(const char *path);

int host_storage_read(uint32_t offset, uint8_t *buf, size_t len);
int host_storage_write(uint32_t offset, const uint8_t *buf, size_t len);

#endif /* HOST_STORAGE_H */
