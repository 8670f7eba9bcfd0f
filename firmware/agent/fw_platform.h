/*
 * fw_platform.h - the interface between the portable agent and core and one platform.
 *
 * A platform (an MCU board, the POSIX executable, the in-process simulator) fills one
 * fw_platform_t with its functions and hands it to fw_init(), which passes it to agent_init();
 * the firmware calls nothing else outside itself. A struct of function pointers rather than
 * link-time symbols lets the simulator and the unit tests swap platforms inside one process.
 * The servo-bus and ADC hooks are the humanoid's devices: the agent never calls them.
 *
 * Every hook must be non-NULL. Hooks are called from the main loop only, never from the
 * timer interrupt; the platform's timer interrupt calls sched_timer_tick() instead.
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
    /* Target time in microseconds; wraps at 2^32 (the core only ever takes differences). */
    uint32_t (*time_us)(void);
    /* A fast free-running clock in nanoseconds for measuring compute time; wraps freely. */
    uint32_t (*clock_ns)(void);

    /* PC link (UART or socket), non-blocking both ways. */
    size_t (*pc_read)(uint8_t *buf, size_t max);
    size_t (*pc_write)(const uint8_t *buf, size_t n);
    /* Bytes pc_write() is guaranteed to accept now: the core writes whole frames or nothing. */
    size_t (*pc_tx_space)(void);

    /* Servo buses (half-duplex byte streams), driven by the Dynamixel driver. */
    unsigned (*bus_count)(void);
    size_t (*bus_write)(unsigned bus, const uint8_t *buf, size_t n);
    size_t (*bus_read)(unsigned bus, uint8_t *buf, size_t max);
    int (*bus_busy)(unsigned bus); /* non-zero while a transmission is still on the wire */

    /* Raw ADC sample of one channel (gyros, accelerometers). */
    uint16_t (*adc_read)(unsigned channel);

    /* Persistent storage (EEPROM, flash page, a file): 0 on success, non-zero on failure. */
    int (*storage_read)(uint32_t offset, uint8_t *buf, size_t len);
    int (*storage_write)(uint32_t offset, const uint8_t *buf, size_t len);

    /* Hold off the timer interrupt (and so the cycle flag) around multi-byte updates. */
    void (*irq_lock)(void);
    void (*irq_unlock)(void);

    /* GNU build-id of the running image: bytes written to out, 0 if unknown. */
    size_t (*build_id)(uint8_t *out, size_t max);
    /* Memory the PC may access: regions written to out, at most max. */
    size_t (*mem_regions)(fw_mem_region_t *out, size_t max);
} fw_platform_t;

/*
 * The platform in use, held here once for every module: fw_init() installs it (a unit test
 * that starts single modules installs its fake), and modules call fw_platform() whenever they
 * need a hook rather than keeping a copy. NULL before anything was installed.
 */
void fw_platform_install(const fw_platform_t *platform);
const fw_platform_t *fw_platform(void);

#endif /* FW_PLATFORM_H */
