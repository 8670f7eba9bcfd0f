/*
 * cm_image.c - build-id and memory regions from the linker script (see cm_image.h).
 *
 * The note is parsed field by field with memcpy: the linker aligns it, but nothing here should
 * rely on that, and a malformed note yields "no build-id" rather than a read past its end.
 */
#include "cm_image.h"

#include <string.h>

extern const uint8_t __cm_build_id_start[];
extern const uint8_t __cm_build_id_end[];
extern const uint8_t __cm_flash_start[];
extern const uint8_t __cm_flash_end[];
extern uint8_t __cm_ram_start[];
extern uint8_t __cm_ram_end[];

#define CM_NOTE_GNU_BUILD_ID 3u

static uint32_t note_word(const uint8_t *p)
{
    uint32_t v;
    memcpy(&v, p, sizeof v); /* the note is in the target's own byte order */
    return v;
}

static size_t align4(size_t n)
{
    return (n + 3u) & ~(size_t)3u;
}

size_t cm_image_build_id(uint8_t *out, size_t max)
{
    const uint8_t *p = __cm_build_id_start;
    size_t left = (size_t)(__cm_build_id_end - __cm_build_id_start);
    while (left >= 12u) {
        size_t namesz = note_word(p);
        size_t descsz = note_word(p + 4);
        uint32_t type = note_word(p + 8);
        size_t total;
        if (namesz > left || descsz > left) {
            return 0;
        }
        total = 12u + align4(namesz) + align4(descsz);
        if (total > left) {
            return 0;
        }
        if (type == CM_NOTE_GNU_BUILD_ID && namesz == 4u && memcmp(p + 12, "GNU", 4) == 0) {
            if (descsz > max) {
                return 0;
            }
            memcpy(out, p + 12u + align4(namesz), descsz);
            return descsz;
        }
        p += total;
        left -= total;
    }
    return 0;
}

static void set_region(fw_mem_region_t *r, uintptr_t start, uintptr_t end, uint8_t flags,
                       const char *name)
{
    r->start = start;
    r->length = end - start;
    r->flags = flags;
    strncpy(r->name, name, sizeof r->name - 1u);
    r->name[sizeof r->name - 1u] = '\0';
}

size_t cm_image_regions(fw_mem_region_t *out, size_t max)
{
    size_t n = 0;
    if (n < max) {
        set_region(&out[n++], (uintptr_t)__cm_flash_start, (uintptr_t)__cm_flash_end,
                   FW_MEM_READABLE, "flash");
    }
    if (n < max) {
        set_region(&out[n++], (uintptr_t)__cm_ram_start, (uintptr_t)__cm_ram_end,
                   FW_MEM_READABLE | FW_MEM_WRITABLE, "ram");
    }
    return n;
}
