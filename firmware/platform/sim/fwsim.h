/*
 * fwsim.h - the in-process simulated robot: the firmware core as a shared library
 * (libhumanoid_sim.so), driven in virtual time by its host (the workbench, through ctypes).
 *
 * The host owns time: nothing happens between calls. fwsim_advance_us() moves virtual time
 * forward event by event: the 10 ms timer tick at every cycle boundary, every ADC sample the
 * host queued (each one read and filtered by the robot layer, as the ADC interrupt would), the
 * end of every servo-bus transmission and the arrival of reply bytes (the bus master is polled
 * at each, as the UART interrupt would), and at least every FWSIM_POLL_US so that a reply
 * timeout is noticed. PC bytes are processed at every event. Compute time (STATUS
 * last_cycle_ns) is real time, measured with CLOCK_MONOTONIC. Not thread-safe: one thread.
 *
 *   int      fwsim_init(const char *storage_path);
 *       (Re)start the firmware with fresh state; storage_path is the file that stands in for
 *       the EEPROM (NULL = no storage; saving then fails with STORAGE_ERROR). 0 = ok, -1 = the
 *       path is too long. Virtual time restarts at 0; both FIFOs, the buses and the ADC queue
 *       are emptied. The bus handler stays installed.
 *   void     fwsim_advance_us(uint32_t us);
 *   uint64_t fwsim_time_us(void);          virtual time since init
 *   size_t   fwsim_pc_to_fw(const uint8_t *data, size_t n);
 *       Host -> firmware UART RX; returns the bytes accepted (FIFO space, FWSIM_RX_BUFFER).
 *   size_t   fwsim_fw_to_pc(uint8_t *out, size_t max);
 *       Firmware UART TX -> host; returns the bytes copied. Frames that do not fit in the TX
 *       FIFO (FWSIM_TX_BUFFER) are dropped whole and counted in STATUS tx_dropped.
 *
 * The body (servos and IMU), supplied by the host:
 *   void     fwsim_set_bus_handler(fwsim_bus_handler_t handler);
 *       handler(bus, data, n, end_us) is called, from inside fwsim_advance_us(), with every
 *       transmission of the firmware's bus master once its last byte has left the line at
 *       end_us (virtual time). NULL: the buses are silent (nobody answers).
 *   int      fwsim_bus_reply(unsigned bus, const uint8_t *data, size_t n, uint64_t start_us);
 *       A status packet whose first byte starts at start_us (usually from within the handler);
 *       its bytes reach the master one byte time (10 us at 1 Mbaud) apart. 0 = queued, -1 =
 *       bad bus or no room (nothing queued).
 *   size_t   fwsim_adc_feed(const uint16_t *samples, size_t count, uint64_t first_us,
 *                           uint32_t period_us);
 *       count ADC samples of FWSIM_ADC_CHANNELS channels each (row-major: gyro x, y, z,
 *       accel x, y, z), the first taken at first_us and the others every period_us; they are
 *       delivered to the firmware when virtual time reaches them. Returns the samples accepted
 *       (the queue holds FWSIM_ADC_QUEUE).
 *   size_t   fwsim_adc_feed_sensed(const double *truth, const double *offset,
 *                                  const double *scale, const double *drift,
 *                                  const double *noise, size_t count, uint64_t first_us,
 *                                  uint32_t period_us);
 *       The same, the samples computed here as the host's sensor model does: channel c of
 *       sample k is (offset[c] + truth[c] * scale[c] + drift[6k + c]) + noise[6k + c],
 *       rounded half to even and clipped to 0..1023 (truth: the true values, offset and
 *       scale: per channel, drift and noise: count rows of 6).
 *
 * Standing replies, so that the host is not called for every poll of its servos:
 *   int      fwsim_bus_canned(unsigned bus, const uint8_t *records, size_t count,
 *                             size_t request_len, size_t reply_len, const uint32_t *delays_us,
 *                             uint32_t *hits_out);
 *       Replaces the bus's table of canned replies with count records (at most
 *       FWSIM_CANNED_MAX), each request_len request bytes followed by reply_len reply bytes
 *       (at most FWSIM_CANNED_REQUEST and FWSIM_CANNED_REPLY). A transmission equal to a
 *       record's request is answered here, the reply's first byte starting delays_us[i] after
 *       the request's last byte ended, and the handler is not called; anything else (or a
 *       reply that does not fit the line) still goes to the handler. The host replaces the
 *       table whenever what its servos would answer changes. The number of times each record
 *       of the table being replaced answered is written to hits_out[0..n), room for
 *       FWSIM_CANNED_MAX (may be NULL); returns n, the size of the replaced table, or -1 for
 *       bad arguments (the table is then empty). count 0 empties the table; fwsim_init and a
 *       new bus handler do too.
 *   int      fwsim_bus_canned_tails(unsigned bus, const uint8_t *tails, size_t tail_len,
 *                                   uint32_t *hits_out);
 *       Reports, like fwsim_bus_canned, how often each record answered since the last report
 *       (hits_out may be NULL) and then, unless tails is NULL, replaces the last tail_len bytes
 *       of every record's reply with the next tail_len bytes of tails (the part of a status
 *       packet that changes between two polls: error, values, checksum). Returns the number
 *       of records, or -1 for a bad bus or a tail longer than the replies.
 *   int      fwsim_bus_canned_servos(unsigned bus, const double *position,
 *                                    const double *velocity, const double *force,
 *                                    const uint32_t *index, const double *coefficients,
 *                                    const uint16_t *overload_at, size_t first, size_t length);
 *       Makes the bus's records (set by fwsim_bus_canned, replies of length + 6 bytes) live
 *       Dynamixel status replies to a READ of length bytes from byte first of the present
 *       position, speed and load: at each answer, record i's values are computed from the
 *       host's arrays as the host's emulator does (position units = c1 * position[index[3i]]
 *       + c0, speed = velocity[index[3i+1]] / c2, load = force[index[3i+2]] / c3 * 1023, c =
 *       coefficients[4i..4i+3]; speed and load as a magnitude rounded half to even and capped
 *       at 1023 with bit 10 when negative, the position rounded and clipped to 0..1023), the
 *       overload bit set when overload_at[i] is not 0 and the load magnitude reaches it, the
 *       checksum recomputed. The arrays stay the host's and must outlive the table (until
 *       the next fwsim_bus_canned). Returns the number of records, or -1.
 *   int      fwsim_bus_canned_present(unsigned bus, uint16_t *present_out);
 *       The present values (position, speed, load) of each live record's last answer, three
 *       per record; returns the number of records, or -1.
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
#define FWSIM_ADC_CHANNELS 6u
#define FWSIM_ADC_QUEUE 1024u
#define FWSIM_POLL_US 50u
#define FWSIM_CANNED_MAX 32u
#define FWSIM_CANNED_REQUEST 16u
#define FWSIM_CANNED_REPLY 64u

typedef void (*fwsim_bus_handler_t)(unsigned bus, const uint8_t *data, size_t n,
                                    uint64_t end_us);

FWSIM_API int fwsim_init(const char *storage_path);
FWSIM_API void fwsim_advance_us(uint32_t us);
FWSIM_API uint64_t fwsim_time_us(void);
FWSIM_API size_t fwsim_pc_to_fw(const uint8_t *data, size_t n);
FWSIM_API size_t fwsim_fw_to_pc(uint8_t *out, size_t max);
FWSIM_API void fwsim_set_bus_handler(fwsim_bus_handler_t handler);
FWSIM_API int fwsim_bus_reply(unsigned bus, const uint8_t *data, size_t n, uint64_t start_us);
FWSIM_API size_t fwsim_adc_feed(const uint16_t *samples, size_t count, uint64_t first_us,
                                uint32_t period_us);
FWSIM_API size_t fwsim_adc_feed_sensed(const double *truth, const double *offset,
                                       const double *scale, const double *drift,
                                       const double *noise, size_t count, uint64_t first_us,
                                       uint32_t period_us);
FWSIM_API int fwsim_bus_canned(unsigned bus, const uint8_t *records, size_t count,
                               size_t request_len, size_t reply_len, const uint32_t *delays_us,
                               uint32_t *hits_out);
FWSIM_API int fwsim_bus_canned_tails(unsigned bus, const uint8_t *tails, size_t tail_len,
                                     uint32_t *hits_out);
FWSIM_API int fwsim_bus_canned_servos(unsigned bus, const double *position,
                                      const double *velocity, const double *force,
                                      const uint32_t *index, const double *coefficients,
                                      const uint16_t *overload_at, size_t first, size_t length);
FWSIM_API int fwsim_bus_canned_present(unsigned bus, uint16_t *present_out);

#endif /* FWSIM_H */
