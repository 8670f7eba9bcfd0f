/*
 * host_image.h - what a host platform reports about its own loaded image: the GNU build-id and
 * the memory regions the PC may access, both read from the program headers of the loaded
 * object (main program or shared library) that contains a given anchor address.
 */
#ifndef HOST_IMAGE_H
#define HOST_IMAGE_H

#include <stddef.h>
#include <stdint.h>

#include "fw_platform.h"

/* Build-id bytes of the object containing anchor into out; 0 if it has none or is not found. */
size_t host_image_build_id(const void *anchor, uint8_t *out, size_t max);

/*
 * Regions of the object containing anchor: every PT_LOAD segment, readable if PF_R and writable
 * if PF_W, except that the PT_GNU_RELRO range is read-only (the loader write-protects it after
 * relocation, so writing there would kill the process).
 */
size_t host_image_regions(const void *anchor, fw_mem_region_t *out, size_t max);

/* The two fw_platform_t hooks every host platform shares: build-id and regions of the image
 * that holds the firmware (found through fw_identity). */
size_t host_image_firmware_build_id(uint8_t *out, size_t max);
size_t host_image_firmware_regions(fw_mem_region_t *out, size_t max);

/* The platform's mem_accessible hook: in an AddressSanitizer build, 0 where ASan has poisoned
 * a byte of [addr, addr + len) (a redzone between globals), so a READ_MEM past the end of one
 * variable is refused instead of aborting the firmware; 1 in a plain build. */
int host_mem_accessible(uintptr_t addr, size_t len);

/* The host platforms raise ticks in the same thread between polls: nothing to hold off. */
void host_irq_lock(void);
void host_irq_unlock(void);

#endif /* HOST_IMAGE_H */
