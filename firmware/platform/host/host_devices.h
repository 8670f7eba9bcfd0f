/*
 * host_devices.h - the servo buses and ADC of a host platform, as plain buffers.
 *
 * Bytes the firmware writes to a bus are queued in that bus's "to servos" FIFO and bytes a
 * simulated servo puts into the "from servos" FIFO are what the firmware reads; ADC channels
 * are values a simulated body sets. Nothing fills them yet: the servo-bus simulation arrives
 * with the Dynamixel driver.
 */
#ifndef HOST_DEVICES_H
#define HOST_DEVICES_H

#include <stddef.h>
#include <stdint.h>

#include "host_ring.h"

#define HOST_BUS_COUNT 2u
#define HOST_ADC_CHANNELS 8u

void host_devices_init(void);
host_ring_t *host_bus_to_servos(unsigned bus);
host_ring_t *host_bus_from_servos(unsigned bus);
void host_adc_set(unsigned channel, uint16_t value);

/* The fw_platform_t hooks. */
unsigned host_bus_count(void);
size_t host_bus_write(unsigned bus, const uint8_t *buf, size_t n);
size_t host_bus_read(unsigned bus, uint8_t *buf, size_t max);
int host_bus_busy(unsigned bus);
uint16_t host_adc_read(unsigned channel);

#endif /* HOST_DEVICES_H */
