/*
 * mem.h - bounds-checked access to target memory for the PC's READ/WRITE requests.
 *
 * The platform reports the regions the PC may touch; every request is checked against them
 * before a single byte moves. A range must lie entirely inside one region with the required
 * access; the arithmetic never computes addr + len, so a range that wraps around the top of the
 * address space is refused instead of slipping past the check.
 */
#ifndef MEM_H
#define MEM_H

#include <stddef.h>
#include <stdint.h>

#include "fw_errors.h"
#include "fw_platform.h"

/* Fetch the region table from the platform; returns the number of regions. */
size_t mem_init(void);

size_t mem_region_count(void);
const fw_mem_region_t *mem_region(size_t index);

/*
 * Is [addr, addr + len) inside one region whose flags include all of need? len 0 is refused.
 * addr is a protocol address (u64); on a target with narrower pointers a wider address is out
 * of range.
 */
int mem_range_ok(uint64_t addr, uint64_t len, uint8_t need);

/* Does [addr, addr + len) touch the protected section (FW_PROTECTED)? Writes there are refused. */
int mem_protected(uint64_t addr, uint64_t len);

/* Checked copy out of target memory: FW_OK or FW_E_OUT_OF_RANGE (nothing copied). */
fw_status_t mem_read(uint64_t addr, uint8_t *out, size_t len);

/* Checked write: FW_OK, FW_E_OUT_OF_RANGE or FW_E_READ_ONLY (nothing written); READ_ONLY also
 * for a range that touches the protected section, even inside a writable region. */
fw_status_t mem_write(uint64_t addr, const uint8_t *data, size_t len);

/* Checked read-modify-write of width bytes under the platform's irq lock; result in out. */
fw_status_t mem_masked_write(uint64_t addr, const uint8_t *value, const uint8_t *mask,
                             size_t width, uint8_t *out);

#endif /* MEM_H */
