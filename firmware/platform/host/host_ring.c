/*
 * host_ring.c - byte FIFO (see host_ring.h).
 */
#include "host_ring.h"

#include <string.h>

void host_ring_init(host_ring_t *r, uint8_t *storage, size_t capacity)
{
    r->buf = storage;
    r->capacity = capacity;
    r->head = 0;
    r->count = 0;
}

void host_ring_clear(host_ring_t *r)
{
    r->head = 0;
    r->count = 0;
}

size_t host_ring_space(const host_ring_t *r)
{
    return r->capacity - r->count;
}

size_t host_ring_count(const host_ring_t *r)
{
    return r->count;
}

size_t host_ring_put(host_ring_t *r, const uint8_t *data, size_t n)
{
    size_t done = 0;
    if (n > host_ring_space(r)) {
        n = host_ring_space(r);
    }
    while (done < n) {
        size_t tail = (r->head + r->count) % r->capacity;
        size_t run = r->capacity - tail;
        if (run > n - done) {
            run = n - done;
        }
        memcpy(&r->buf[tail], &data[done], run);
        r->count += run;
        done += run;
    }
    return done;
}

const uint8_t *host_ring_peek(const host_ring_t *r, size_t *n)
{
    size_t run = r->capacity - r->head;
    *n = run < r->count ? run : r->count;
    return &r->buf[r->head];
}

void host_ring_drop(host_ring_t *r, size_t n)
{
    if (n > r->count) {
        n = r->count;
    }
    r->head = (r->head + n) % r->capacity;
    r->count -= n;
}

size_t host_ring_get(host_ring_t *r, uint8_t *out, size_t max)
{
    size_t done = 0;
    while (done < max && r->count > 0) {
        size_t run;
        const uint8_t *p = host_ring_peek(r, &run);
        if (run > max - done) {
            run = max - done;
        }
        memcpy(&out[done], p, run);
        host_ring_drop(r, run);
        done += run;
    }
    return done;
}
