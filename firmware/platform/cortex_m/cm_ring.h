/*
 * cm_ring.h - a byte ring shared between one interrupt handler and the main loop.
 *
 * Exactly one side puts and the other gets (single producer, single consumer), so no lock is
 * needed: each index is written by one side only, as one aligned 32-bit store, and the data
 * byte is stored before the index that publishes it (both through volatile, which the compiler
 * keeps in order; the Cortex-M3 does not reorder its own stores). The capacity must be a power
 * of two; the indices run freely and wrap at 2^32.
 */
#ifndef CM_RING_H
#define CM_RING_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    volatile uint8_t *data;
    uint32_t mask;          /* capacity - 1 */
    volatile uint32_t head; /* written by the producer only */
    volatile uint32_t tail; /* written by the consumer only */
} cm_ring_t;

/* capacity must be a power of two; returns -1 (and leaves the ring unusable) otherwise. */
int cm_ring_init(cm_ring_t *ring, volatile uint8_t *storage, uint32_t capacity);

uint32_t cm_ring_used(const cm_ring_t *ring);
uint32_t cm_ring_space(const cm_ring_t *ring);

/* Producer side: append one byte; 0 if the ring is full. */
int cm_ring_put_byte(cm_ring_t *ring, uint8_t byte);
/* Producer side: append up to n bytes; returns how many fitted. */
size_t cm_ring_put(cm_ring_t *ring, const uint8_t *buf, size_t n);

/* Consumer side: take one byte into *out; 0 if the ring is empty. */
int cm_ring_get_byte(cm_ring_t *ring, uint8_t *out);
/* Consumer side: take up to max bytes; returns how many. */
size_t cm_ring_get(cm_ring_t *ring, uint8_t *buf, size_t max);

#endif /* CM_RING_H */
