/*
 * host_ring.h - a fixed-capacity byte FIFO for the host platforms' UART and bus buffers.
 */
#ifndef HOST_RING_H
#define HOST_RING_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    uint8_t *buf;
    size_t capacity;
    size_t head; /* next byte to read */
    size_t count;
} host_ring_t;

void host_ring_init(host_ring_t *r, uint8_t *storage, size_t capacity);
void host_ring_clear(host_ring_t *r);
size_t host_ring_space(const host_ring_t *r);
size_t host_ring_count(const host_ring_t *r);
/* Copy in as much as fits; returns bytes accepted. */
size_t host_ring_put(host_ring_t *r, const uint8_t *data, size_t n);
/* Copy out up to max bytes; returns bytes copied. */
size_t host_ring_get(host_ring_t *r, uint8_t *out, size_t max);
/* The longest contiguous run of queued bytes (for a direct write() to a socket). */
const uint8_t *host_ring_peek(const host_ring_t *r, size_t *n);
void host_ring_drop(host_ring_t *r, size_t n);

#endif /* HOST_RING_H */
