/*
 * host_devices.c - buffered servo buses and ADC values (see host_devices.h).
 */
#include "host_devices.h"

#define HOST_BUS_BUFFER 1024u

static uint8_t bus_out_storage[HOST_BUS_COUNT][HOST_BUS_BUFFER];
static uint8_t bus_in_storage[HOST_BUS_COUNT][HOST_BUS_BUFFER];
static host_ring_t bus_out[HOST_BUS_COUNT];
static host_ring_t bus_in[HOST_BUS_COUNT];
static uint16_t adc_values[HOST_ADC_CHANNELS];

void host_devices_init(void)
{
    unsigned i;
    for (i = 0; i < HOST_BUS_COUNT; i++) {
        host_ring_init(&bus_out[i], bus_out_storage[i], HOST_BUS_BUFFER);
        host_ring_init(&bus_in[i], bus_in_storage[i], HOST_BUS_BUFFER);
    }
    for (i = 0; i < HOST_ADC_CHANNELS; i++) {
        adc_values[i] = 0;
    }
}

host_ring_t *host_bus_to_servos(unsigned bus)
{
    return bus < HOST_BUS_COUNT ? &bus_out[bus] : NULL;
}

host_ring_t *host_bus_from_servos(unsigned bus)
{
    return bus < HOST_BUS_COUNT ? &bus_in[bus] : NULL;
}

void host_adc_set(unsigned channel, uint16_t value)
{
    if (channel < HOST_ADC_CHANNELS) {
        adc_values[channel] = value;
    }
}

unsigned host_bus_count(void)
{
    return HOST_BUS_COUNT;
}

size_t host_bus_write(unsigned bus, const uint8_t *buf, size_t n)
{
    return bus < HOST_BUS_COUNT ? host_ring_put(&bus_out[bus], buf, n) : 0;
}

size_t host_bus_read(unsigned bus, uint8_t *buf, size_t max)
{
    return bus < HOST_BUS_COUNT ? host_ring_get(&bus_in[bus], buf, max) : 0;
}

int host_bus_busy(unsigned bus)
{
    (void)bus;
    return 0; /* buffers transmit instantly */
}

uint16_t host_adc_read(unsigned channel)
{
    return channel < HOST_ADC_CHANNELS ? adc_values[channel] : 0;
}
