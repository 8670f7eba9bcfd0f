/*
 * mem.c - region table and checked memory access (see mem.h).
 *
 * Copies go byte by byte through volatile pointers: the target may be a peripheral register or
 * a variable the control cycle updates, and the compiler must neither widen nor elide accesses.
 */
#include "mem.h"

#include "fw_config.h"

#if defined(__GNUC__)
#define MEM_HIDDEN __attribute__((visibility("hidden")))
#else
#define MEM_HIDDEN
#endif

/* The bounds of the protected section (see FW_PROTECTED), defined by the linker. */
extern const uint8_t __start_fw_protected[] MEM_HIDDEN;
extern const uint8_t __stop_fw_protected[] MEM_HIDDEN;

static fw_mem_region_t mem_regions[FW_MEM_REGIONS_MAX] FW_PROTECTED;
static size_t mem_count FW_PROTECTED;

size_t mem_init(void)
{
    size_t i;
    const fw_platform_t *platform = fw_platform();
    /* No mem_regions hook: no region, so every memory request is refused. */
    mem_count = platform->mem_regions != 0 ? platform->mem_regions(mem_regions, FW_MEM_REGIONS_MAX)
                                           : 0u;
    if (mem_count > FW_MEM_REGIONS_MAX) {
        mem_count = FW_MEM_REGIONS_MAX;
    }
    for (i = 0; i < mem_count; i++) {
        /* A platform name that fills the array would otherwise be read past its end. */
        mem_regions[i].name[FW_MEM_REGION_NAME_MAX - 1u] = '\0';
    }
    return mem_count;
}

size_t mem_region_count(void)
{
    return mem_count;
}

const fw_mem_region_t *mem_region(size_t index)
{
    return index < mem_count ? &mem_regions[index] : 0;
}

/* Can addr be a pointer on this target at all? */
static int addressable(uint64_t addr)
{
#if UINTPTR_MAX < UINT64_MAX
    return addr <= (uint64_t)UINTPTR_MAX;
#else
    (void)addr;
    return 1;
#endif
}

static int inside(const fw_mem_region_t *r, uint64_t addr, uint64_t len)
{
    uint64_t start = (uint64_t)r->start;
    uint64_t length = (uint64_t)r->length;
    /* Equivalent to start <= addr && addr + len <= start + length, without any overflow. */
    return addr >= start && len <= length && addr - start <= length - len;
}

/* The region holding the whole range, or NULL. */
static const fw_mem_region_t *find(uint64_t addr, uint64_t len)
{
    size_t i;
    if (len == 0 || !addressable(addr)) {
        return 0;
    }
    for (i = 0; i < mem_count; i++) {
        if (inside(&mem_regions[i], addr, len)) {
            return &mem_regions[i];
        }
    }
    return 0;
}

int mem_range_ok(uint64_t addr, uint64_t len, uint8_t need)
{
    /* Regions may overlap (a platform may list a read-only view of writable RAM), so look on. */
    size_t i;
    if (len == 0 || !addressable(addr)) {
        return 0;
    }
    for (i = 0; i < mem_count; i++) {
        if ((mem_regions[i].flags & need) == need && inside(&mem_regions[i], addr, len)) {
            return 1;
        }
    }
    return 0;
}

int mem_protected(uint64_t addr, uint64_t len)
{
    uint64_t start = (uint64_t)(uintptr_t)__start_fw_protected;
    uint64_t end = (uint64_t)(uintptr_t)__stop_fw_protected;
    /* [addr, addr + len) meets [start, end), computed without addr + len overflowing. */
    return len != 0 && start < end && addr < end && (addr >= start || start - addr < len);
}

static volatile uint8_t *target_ptr(uint64_t addr)
{
    return (volatile uint8_t *)(uintptr_t)addr;
}

/* Does the platform let [addr, addr + len) be touched (see fw_platform_t.mem_accessible)? */
static int accessible(uint64_t addr, size_t len)
{
    const fw_platform_t *p = fw_platform();
    return p == 0 || p->mem_accessible == 0 || len == 0 ||
           p->mem_accessible((uintptr_t)addr, len) != 0;
}

fw_status_t mem_read(uint64_t addr, uint8_t *out, size_t len)
{
    volatile const uint8_t *src;
    size_t i;
    if (!mem_range_ok(addr, len, FW_MEM_READABLE) || !accessible(addr, len)) {
        return FW_E_OUT_OF_RANGE;
    }
    src = target_ptr(addr);
    for (i = 0; i < len; i++) {
        out[i] = src[i];
    }
    return FW_OK;
}

/* Why a write is refused: READ_ONLY if the range is readable memory, else OUT_OF_RANGE. */
static fw_status_t write_refusal(uint64_t addr, size_t len)
{
    const fw_mem_region_t *r = find(addr, len);
    if (!accessible(addr, len)) {
        return FW_E_OUT_OF_RANGE;
    }
    return r != 0 && (r->flags & FW_MEM_READABLE) ? FW_E_READ_ONLY : FW_E_OUT_OF_RANGE;
}

/* May the PC write [addr, addr + len)? Also never into the protocol's own state. */
static int writable(uint64_t addr, size_t len, uint8_t need)
{
    return mem_range_ok(addr, len, need) && !mem_protected(addr, len) && accessible(addr, len);
}

fw_status_t mem_write(uint64_t addr, const uint8_t *data, size_t len)
{
    volatile uint8_t *dst;
    size_t i;
    if (!writable(addr, len, FW_MEM_WRITABLE)) {
        return write_refusal(addr, len);
    }
    dst = target_ptr(addr);
    fw_platform_lock();
    /* The source may be the RX buffer itself if the PC writes there; copy forwards or back. */
    if ((uintptr_t)data < (uintptr_t)addr) {
        for (i = len; i > 0; i--) {
            dst[i - 1u] = data[i - 1u];
        }
    } else {
        for (i = 0; i < len; i++) {
            dst[i] = data[i];
        }
    }
    fw_platform_unlock();
    return FW_OK;
}

fw_status_t mem_masked_write(uint64_t addr, const uint8_t *value, const uint8_t *mask,
                             size_t width, uint8_t *out)
{
    volatile uint8_t *dst;
    size_t i;
    if (!writable(addr, width, FW_MEM_READABLE | FW_MEM_WRITABLE)) {
        return write_refusal(addr, width);
    }
    dst = target_ptr(addr);
    fw_platform_lock();
    for (i = 0; i < width; i++) {
        dst[i] = (uint8_t)((dst[i] & (uint8_t)~mask[i]) | (value[i] & mask[i]));
        out[i] = dst[i];
    }
    fw_platform_unlock();
    return FW_OK;
}
