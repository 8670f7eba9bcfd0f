/*
 * cm_image.h - what the Cortex-M image reports about itself, from its linker script's symbols:
 * the GNU build-id (the note the linker placed between __cm_build_id_start and _end) and the
 * memory regions the PC may access (flash readable only, RAM readable and writable).
 */
#ifndef CM_IMAGE_H
#define CM_IMAGE_H

#include <stddef.h>
#include <stdint.h>

#include "fw_platform.h"

size_t cm_image_build_id(uint8_t *out, size_t max);
size_t cm_image_regions(fw_mem_region_t *out, size_t max);

#endif /* CM_IMAGE_H */
