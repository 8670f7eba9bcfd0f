/*
 * cm_ring.c - the interrupt-safe byte ring (see cm_ring.h).
 */
#include "cm_ring.h"

int cm_ring_init(cm_ring_t *ring, volatile uint8_t *storage, uint32_t capacity)
{
    ring->data = storage;
    ring->head = 0;
    ring->tail = 0;
    if (capacity == 0 || (capacity & (capacity - 1u)) != 0) {
        ring->mask = 0;
        ring->data = 0;
        return -1;
    }
    ring->mask = capacity - 1u;
    return 0;
}

uint32_t cm_ring_used(const cm_ring_t *ring)
{
    return ring->head - ring->tail;
}

uint32_t cm_ring_space(const cm_ring_t *ring)
{
    if (ring->data == 0) {
        return 0;
    }
    return ring->mask + 1u - (ring->head - ring->tail);
}

int cm_ring_put_byte(cm_ring_t *ring, uint8_t byte)
{
    uint32_t head = ring->head;
    if (cm_ring_space(ring) == 0) {
        return 0;
    }
    ring->data[head & ring->mask] = byte;
    ring->head = head + 1u; /* publishes the byte */
    return 1;
}

size_t cm_ring_put(cm_ring_t *ring, const uint8_t *buf, size_t n)
{
    size_t i;
    for (i = 0; i < n; i++) {
        if (!cm_ring_put_byte(ring, buf[i])) {
            break;
        }
    }
    return i;
}

int cm_ring_get_byte(cm_ring_t *ring, uint8_t *out)
{
    uint32_t tail = ring->tail;
    if (ring->head == tail) {
        return 0;
    }
    *out = ring->data[tail & ring->mask];
    ring->tail = tail + 1u; /* frees the slot only after the byte was read */
    return 1;
}

size_t cm_ring_get(cm_ring_t *ring, uint8_t *buf, size_t max)
{
    size_t i;
    for (i = 0; i < max; i++) {
        if (!cm_ring_get_byte(ring, &buf[i])) {
            break;
        }
    }
    return i;
}
