/*
 * host_devices.h - the servo buses and ADC of a host platform: timed half-duplex lines and
 * sample registers.
 *
 * Each bus behaves like a 1 Mbaud RS-485 line seen from the master's UART: bytes written take
 * one byte time each to leave (bus_busy() is true until the last stop bit is out), and when a
 * transmission has completely left the line host_bus_service() hands it to the listener (the
 * simulated servos) together with the time its last byte ended. The listener answers by
 * queueing reply bytes with host_bus_deliver(); each byte becomes readable only once it has
 * fully arrived, one byte time after the previous. Without a listener the bus is silent: bytes
 * still take their time on the wire and nobody answers, so the bus master's reply timeouts are
 * what keeps it going (the POSIX program has no body).
 *
 * The ADC channels are registers that the platform's sample source sets (the simulated IMU);
 * adc_read() returns the latest sample. Times are the platform's microsecond clock (wrapping
 * u32, compared by difference only). One thread: no locking.
 */
#ifndef HOST_DEVICES_H
#define HOST_DEVICES_H

#include <stddef.h>
#include <stdint.h>

#include "fw_devices.h"

#define HOST_BUS_COUNT 2u
#define HOST_ADC_CHANNELS 8u
/* 10 bits per byte (start, 8 data, stop) at 1 Mbaud. */
#define HOST_BUS_BYTE_US 10u
/* Reply bytes that may be in flight towards the master on one bus. */
#define HOST_BUS_RX_CAPACITY 512u
/* Largest transmission buffered before the listener takes it. */
#define HOST_BUS_TX_CAPACITY 512u

/* Receives what the master sent once its last byte has left the line at end_us. */
typedef void (*host_bus_listener_t)(void *ctx, unsigned bus, const uint8_t *data, size_t n,
                                    uint32_t end_us);

/* Start with silent, idle buses and zeroed ADC registers; now_us is the platform's clock. */
void host_devices_init(uint32_t (*now_us)(void));

/* Who hears the master (NULL: nobody, a silent bus). */
void host_bus_set_listener(host_bus_listener_t listener, void *ctx);

/* Hand every transmission that has completely left its line to the listener; returns how
 * many were handed over. Call before the bus master looks at its ports. */
unsigned host_bus_service(void);

/* Queue reply bytes whose first byte starts at start_us: 0 on success, -1 for a bad bus or if
 * they do not fit (then nothing is queued, as if the reply collided on the line). */
int host_bus_deliver(unsigned bus, const uint8_t *data, size_t n, uint32_t start_us);

/* Microseconds from now until the next bus event (a transmission ending, the last queued
 * reply byte arriving), or UINT32_MAX if no bus expects one. */
uint32_t host_bus_next_event_in(void);

void host_adc_set(unsigned channel, uint16_t value);

/* The fw_devices_t hooks, and the table of them the host platforms hand to fw_init(). */
unsigned host_bus_count(void);
size_t host_bus_write(unsigned bus, const uint8_t *buf, size_t n);
size_t host_bus_read(unsigned bus, uint8_t *buf, size_t max);
int host_bus_busy(unsigned bus);
uint16_t host_adc_read(unsigned channel);
extern const fw_devices_t host_device_hooks;

#endif /* HOST_DEVICES_H */
