/*
 * fw_platform.h - everything the agent needs from the firmware that embeds it, in one table.
 *
 * The firmware fills one fw_platform_t with its functions and hands it to agent_init(); the
 * agent calls nothing else outside itself. Four hooks are required: time_us (a time source),
 * pc_read (a byte in), pc_write (bytes out) and pc_tx_space (how many bytes out fit now).
 * Every other hook may be NULL, and the agent then does without: no storage means parameters
 * cannot be saved or loaded (SAVE answers STORAGE_ERROR), no build_id means HELLO reports
 * none, no mem_regions means every memory request is refused, no irq_lock means nothing is
 * masked around multi-byte updates (fine when no interrupt handler touches the agent's
 * variables), no clock_ns means cycle times are measured with time_us.
 *
 * Hooks are called from the main loop only, never from an interrupt; the firmware's timer
 * interrupt calls sched_timer_tick() instead. A struct of function pointers rather than
 * link-time symbols lets the simulator and the unit tests swap platforms inside one process.
 */
#ifndef FW_PLATFORM_H
#define FW_PLATFORM_H

#include <stddef.h>
#include <stdint.h>

#include "fw_config.h"

#define FW_MEM_READABLE 0x01u
#define FW_MEM_WRITABLE 0x02u

/*
 * The firmware's own protocol state (the region table, the command tables, the platform
 * pointer, the link's rings and decoder, the stream table) lives in the section fw_protected:
 * a PC write there could lift the bounds check or send the firmware through a wild pointer.
 * mem.c refuses every write that touches the section (READ_ONLY), whatever region holds it;
 * reads stay allowed. The linker supplies its bounds (__start_/__stop_fw_protected, by GNU ld
 * for any section named like a C identifier, or by a linker script that places it).
 */
#if defined(__GNUC__)
#define FW_PROTECTED __attribute__((section("fw_protected")))
#else
#define FW_PROTECTED
#endif

/* One contiguous range of the target's address space the PC may access. */
typedef struct {
    uintptr_t start;
    uintptr_t length;
    uint8_t flags; /* FW_MEM_READABLE | FW_MEM_WRITABLE */
    char name[FW_MEM_REGION_NAME_MAX];
} fw_mem_region_t;

typedef struct {
    /* Required. Target time in microseconds; wraps at 2^32 (the agent only takes
     * differences). It stamps log messages, status and stream samples. */
    uint32_t (*time_us)(void);
    /* Optional. A fast free-running clock in nanoseconds for measuring compute time. */
    uint32_t (*clock_ns)(void);

    /* Required. The PC link (a UART, a USB CDC endpoint, a socket), non-blocking both ways:
     * pc_read returns the bytes received so far (0 if none), pc_write queues bytes. */
    size_t (*pc_read)(uint8_t *buf, size_t max);
    size_t (*pc_write)(const uint8_t *buf, size_t n);
    /* Required. Bytes pc_write() is guaranteed to accept now: the agent writes whole frames
     * or nothing (a frame that does not fit is dropped and counted, never half-sent). */
    size_t (*pc_tx_space)(void);

    /* Optional. Persistent storage for the parameters (EEPROM, a flash page, a file) of at
     * least param_image_size() bytes from offset 0: 0 on success, non-zero on failure. */
    int (*storage_read)(uint32_t offset, uint8_t *buf, size_t len);
    int (*storage_write)(uint32_t offset, const uint8_t *buf, size_t len);

    /* Optional. Hold off the interrupts whose handlers touch variables the PC reads or
     * writes, around multi-byte accesses; must nest. */
    void (*irq_lock)(void);
    void (*irq_unlock)(void);

    /* Optional. GNU build-id of the running image: bytes written to out, 0 if unknown. */
    size_t (*build_id)(uint8_t *out, size_t max);
    /* Optional. Memory the PC may access: regions written to out, at most max. */
    size_t (*mem_regions)(fw_mem_region_t *out, size_t max);
    /* Optional. 0 if [addr, addr + len) must not be touched although it lies inside a region
     * (a sanitiser's poisoned redzones between globals in a host build); NULL: every byte
     * inside a region may be read and written. */
    int (*mem_accessible)(uintptr_t addr, size_t len);
} fw_platform_t;

/*
 * The platform in use, held here once for every module: agent_init() installs it (a unit
 * test that starts single modules installs its fake), and modules call fw_platform() whenever
 * they need a hook rather than keeping a copy. NULL before anything was installed.
 */
void fw_platform_install(const fw_platform_t *platform);
const fw_platform_t *fw_platform(void);

/* 1 if the four required hooks are set. */
int fw_platform_usable(const fw_platform_t *platform);

/* The optional hooks through their fallbacks (for the agent's modules). */
void fw_platform_lock(void);
void fw_platform_unlock(void);
uint32_t fw_platform_clock_ns(void);

#endif /* FW_PLATFORM_H */
