/*
 * test_platform.h - an in-memory fw_platform_t (and idle fw_devices_t) for the unit tests.
 *
 * Time and the compute clock are plain variables the test sets; storage is a RAM array that
 * starts erased (0xFF) and can be told to fail; the PC link is two FIFOs; the memory regions
 * the core sees are chosen by the test (by default a writable RAM array and a "read-only"
 * array, which is really writable so that a wrongly allowed write is caught instead of
 * faulting). Helpers encode requests into the RX FIFO and decode frames out of the TX FIFO.
 */
#ifndef TEST_PLATFORM_H
#define TEST_PLATFORM_H

#include <stddef.h>
#include <stdint.h>

#include "frame.h"
#include "fw_devices.h"
#include "fw_platform.h"
#include "host_ring.h"

#define TP_STORAGE_SIZE 1024u
#define TP_RAM_SIZE 256u
#define TP_ROM_SIZE 64u
#define TP_TX_SIZE 65536u

extern uint32_t tp_time_us;
extern uint32_t tp_clock_ns;
extern uint32_t tp_clock_step_ns;  /* added to tp_clock_ns by every clock_ns() call */
extern uint8_t tp_storage[TP_STORAGE_SIZE];
extern int tp_storage_fail;
extern unsigned tp_storage_writes;
extern unsigned tp_lock_depth;      /* current nesting of irq_lock */
extern unsigned tp_locks_taken;
extern size_t tp_tx_limit;          /* pc_tx_space() never reports more than this */
extern fw_mem_region_t tp_regions[FW_MEM_REGIONS_MAX];
extern size_t tp_region_count;
extern uintptr_t tp_hole_start;  /* mem_accessible() refuses [start, start + length) */
extern size_t tp_hole_length;
/* The regions sit between guard bytes, so "just outside" is never another region. */
typedef struct {
    uint8_t guard0[64];
    uint8_t ram[TP_RAM_SIZE];
    uint8_t guard1[64];
    uint8_t rom[TP_ROM_SIZE];
    uint8_t guard2[64];
} tp_memory_t;
extern tp_memory_t tp_mem;
#define tp_ram (tp_mem.ram)
#define tp_rom (tp_mem.rom)
extern host_ring_t tp_rx;
extern host_ring_t tp_tx;

/* A frame received from the firmware, copied out of the test decoder. */
typedef struct {
    uint8_t cmd;
    uint8_t seq;
    uint16_t dlen;
    uint8_t data[FW_MAX_PAYLOAD];
} tp_frame_t;

/* Reset every fake to its default; the default regions are ram (RW) and rom (R). */
void tp_reset(void);
const fw_platform_t *tp_platform(void);
const fw_devices_t *tp_devices(void);

/* Put one encoded frame into the firmware's RX FIFO. */
void tp_send(uint8_t cmd, uint8_t seq, const uint8_t *data, size_t len);
/* Put raw bytes into the firmware's RX FIFO. */
void tp_send_raw(const uint8_t *bytes, size_t len);

/* Take the next complete frame out of the TX FIFO: 1 if one was there, 0 if not. */
int tp_recv(tp_frame_t *out);
/* Skip frames until one with the given cmd arrives: 1 if found. */
int tp_recv_cmd(uint8_t cmd, tp_frame_t *out);
/* Discard everything the firmware has sent. */
void tp_drain(void);

/* fw_init with the test platform plus one poll, then drop the start-up log message. */
void tp_start_firmware(void);
/* Send a request, poll once, and return the reply to it (asserts that one came). */
void tp_request(uint8_t cmd, uint8_t seq, const uint8_t *data, size_t len, tp_frame_t *reply);
/* Raise the timer tick and poll: one control cycle. */
void tp_cycle(void);

#endif /* TEST_PLATFORM_H */
