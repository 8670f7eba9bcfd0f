/*
 * fwsim.h - the in-process simulated robot: the firmware core as a shared library
 * (libhumanoid_sim.so), driven in virtual time by its host (the workbench, through ctypes).
 *
 * The host owns time: nothing happens between calls. fwsim_advance_us() moves virtual time
 * forward, raising the 10 ms timer tick at every cycle boundary it crosses and running the main
 * loop (PC bytes are processed at least once per call and at every tick). The PC link is a pair
 * of byte FIFOs the host fills and drains. Compute time (STATUS last_cycle_ns) is real time,
 * measured with CLOCK_MONOTONIC. The library is not thread-safe: call it from one thread.
 *
 *   int      fwsim_init(const char *storage_path);
 *       (Re)start the firmware with fresh state; storage_path is the file that stands in for
 *       the EEPROM (NULL = no storage; saving then fails with STORAGE_ERROR). 0 = ok, -1 = the
 *       path is too long. Virtual time restarts at 0, both FIFOs are emptied.
 *   void     fwsim_advance_us(uint32_t us);
 *   uint64_t fwsim_time_us(void);          virtual time since init
 *   size_t   fwsim_pc_to_fw(const uint8_t *data, size_t n);
 *       Host -> firmware UART RX; returns the bytes accepted (FIFO space, FWSIM_RX_BUFFER).
 *   size_t   fwsim_fw_to_pc(uint8_t *out, size_t max);
 *       Firmware UART TX -> host; returns the bytes copied. Frames that do not fit in the TX
 *       FIFO (FWSIM_TX_BUFFER) are dropped whole and counted in STATUS tx_dropped.
 */
#ifndef FWSIM_H
#define FWSIM_H

#include <stddef.h>
#include <stdint.h>

#if defined(__GNUC__)
#define FWSIM_API __attribute__((visibility("default")))
#else
#define FWSIM_API
#endif

#define FWSIM_RX_BUFFER 16384u
#define FWSIM_TX_BUFFER 65536u

FWSIM_API int fwsim_init(const char *storage_path);
FWSIM_API void fwsim_advance_us(uint32_t us);
FWSIM_API uint64_t fwsim_time_us(void);
FWSIM_API size_t fwsim_pc_to_fw(const uint8_t *data, size_t n);
FWSIM_API size_t fwsim_fw_to_pc(uint8_t *out, size_t max);

#endif /* FWSIM_H */
