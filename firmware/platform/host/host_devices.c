/*
 * host_devices.c - timed servo bus lines and ADC registers (see host_devices.h).
 *
 * A bus keeps the bytes being transmitted (handed over whole when the line goes quiet, which
 * is when a real servo would act on the packet) and a queue of reply bytes with the time each
 * one has completely arrived. Arrival times only ever grow along the queue, so reading stops at
 * the first byte still on its way.
 */
#include "host_devices.h"

#include "fw_platform.h"

typedef struct {
    uint8_t tx[HOST_BUS_TX_CAPACITY];
    size_t tx_len;
    uint32_t tx_end_us;      /* when the last byte written leaves the line */
    uint8_t rx[HOST_BUS_RX_CAPACITY];
    uint32_t rx_at[HOST_BUS_RX_CAPACITY];
    size_t rx_head;
    size_t rx_count;
} host_line_t;

/* Lengths, function and context pointers: protected from PC writes (see FW_PROTECTED). */
static host_line_t lines[HOST_BUS_COUNT] FW_PROTECTED;
static uint16_t adc_values[HOST_ADC_CHANNELS];
static uint32_t (*clock_us)(void) FW_PROTECTED;
static host_bus_listener_t listener FW_PROTECTED;
static void *listener_ctx FW_PROTECTED;

static uint32_t zero_clock(void)
{
    return 0u;
}

/* a is at or before b on the wrapping clock. */
static int not_after(uint32_t a, uint32_t b)
{
    return (int32_t)(b - a) >= 0;
}

void host_devices_init(uint32_t (*now_us)(void))
{
    unsigned i;
    clock_us = now_us != NULL ? now_us : zero_clock;
    for (i = 0; i < HOST_BUS_COUNT; i++) {
        lines[i].tx_len = 0;
        lines[i].tx_end_us = clock_us();
        lines[i].rx_head = 0;
        lines[i].rx_count = 0;
    }
    for (i = 0; i < HOST_ADC_CHANNELS; i++) {
        adc_values[i] = 0;
    }
    listener = NULL;
    listener_ctx = NULL;
}

void host_bus_set_listener(host_bus_listener_t fn, void *ctx)
{
    listener = fn;
    listener_ctx = ctx;
}

unsigned host_bus_service(void)
{
    unsigned bus, handed = 0;
    uint32_t now = clock_us();
    for (bus = 0; bus < HOST_BUS_COUNT; bus++) {
        host_line_t *l = &lines[bus];
        if (l->tx_len == 0 || !not_after(l->tx_end_us, now)) {
            continue;
        }
        if (listener != NULL) {
            listener(listener_ctx, bus, l->tx, l->tx_len, l->tx_end_us);
        }
        l->tx_len = 0;
        handed++;
    }
    return handed;
}

int host_bus_deliver(unsigned bus, const uint8_t *data, size_t n, uint32_t start_us)
{
    host_line_t *l;
    size_t i;
    uint32_t at = start_us;
    if (bus >= HOST_BUS_COUNT || (data == NULL && n > 0)) {
        return -1;
    }
    l = &lines[bus];
    if (n > HOST_BUS_RX_CAPACITY - l->rx_count) {
        return -1;
    }
    if (l->rx_count > 0) {
        /* The line carries one byte at a time: a reply cannot overtake the one before it. */
        uint32_t last = l->rx_at[(l->rx_head + l->rx_count - 1u) % HOST_BUS_RX_CAPACITY];
        if (not_after(at, last)) {
            at = last;
        }
    }
    for (i = 0; i < n; i++) {
        size_t slot = (l->rx_head + l->rx_count) % HOST_BUS_RX_CAPACITY;
        at += HOST_BUS_BYTE_US;
        l->rx[slot] = data[i];
        l->rx_at[slot] = at;
        l->rx_count++;
    }
    return 0;
}

uint32_t host_bus_next_event_in(void)
{
    unsigned bus;
    uint32_t now = clock_us();
    uint32_t best = UINT32_MAX;
    for (bus = 0; bus < HOST_BUS_COUNT; bus++) {
        const host_line_t *l = &lines[bus];
        if (l->tx_len > 0) {
            uint32_t in = not_after(l->tx_end_us, now) ? 0u : l->tx_end_us - now;
            best = in < best ? in : best;
        }
        if (l->rx_count > 0) {
            uint32_t last = l->rx_at[(l->rx_head + l->rx_count - 1u) % HOST_BUS_RX_CAPACITY];
            if (!not_after(last, now) && last - now < best) {
                best = last - now;
            }
        }
    }
    return best;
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
    host_line_t *l;
    uint32_t now, start;
    size_t room;
    if (bus >= HOST_BUS_COUNT || buf == NULL) {
        return 0;
    }
    l = &lines[bus];
    room = HOST_BUS_TX_CAPACITY - l->tx_len;
    n = n < room ? n : room;
    if (n == 0) {
        return 0;
    }
    now = clock_us();
    /* Back-to-back writes queue behind the bytes still leaving. */
    start = (l->tx_len > 0 && !not_after(l->tx_end_us, now)) ? l->tx_end_us : now;
    for (room = 0; room < n; room++) {
        l->tx[l->tx_len++] = buf[room];
    }
    l->tx_end_us = start + (uint32_t)n * HOST_BUS_BYTE_US;
    return n;
}

size_t host_bus_read(unsigned bus, uint8_t *buf, size_t max)
{
    host_line_t *l;
    size_t done = 0;
    uint32_t now;
    if (bus >= HOST_BUS_COUNT || buf == NULL) {
        return 0;
    }
    l = &lines[bus];
    now = clock_us();
    while (done < max && l->rx_count > 0 && not_after(l->rx_at[l->rx_head], now)) {
        buf[done++] = l->rx[l->rx_head];
        l->rx_head = (l->rx_head + 1u) % HOST_BUS_RX_CAPACITY;
        l->rx_count--;
    }
    return done;
}

int host_bus_busy(unsigned bus)
{
    if (bus >= HOST_BUS_COUNT) {
        return 0;
    }
    return lines[bus].tx_len > 0 || !not_after(lines[bus].tx_end_us, clock_us());
}

uint16_t host_adc_read(unsigned channel)
{
    return channel < HOST_ADC_CHANNELS ? adc_values[channel] : 0;
}

const fw_devices_t host_device_hooks = {
    host_bus_count, host_bus_write, host_bus_read, host_bus_busy, host_adc_read,
};
