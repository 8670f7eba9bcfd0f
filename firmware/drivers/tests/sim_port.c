/*
 * Implementation of the timed bus double (see sim_port.h). The servo side implements PING,
 * READ, WRITE and SYNC_WRITE with the RX control table layout, enough to exercise the master.
 */
#include "sim_port.h"

#include <string.h>

void sim_init(sim_port_t *sim, uint32_t start_us)
{
    memset(sim, 0, sizeof *sim);
    sim->now = start_us;
    sim->tx_busy_until = start_us;
    sim->byte_us = 10u;
}

sim_servo_t *sim_add_servo(sim_port_t *sim, uint8_t id, uint16_t return_delay_us)
{
    sim_servo_t *s = &sim->servos[sim->servo_count++];
    memset(s, 0, sizeof *s);
    s->id = id;
    s->present = 1u;
    s->status_return_level = 1u;
    s->return_delay_us = return_delay_us;
    s->table[DXL_ADDR_MODEL] = 28u;
    s->table[DXL_ADDR_ID] = id;
    dxl_put_u16(&s->table[DXL_ADDR_PRESENT_POSITION], (uint16_t)(500u + id));
    return s;
}

/* Keeps the receive queue ordered by arrival time: a late reply queued earlier must not hold
 * back a prompt one from another servo. */
static void rx_insert(sim_port_t *sim, uint8_t byte, uint32_t at)
{
    size_t i = sim->rx_count;
    if (sim->rx_count >= SIM_RX_CAP) {
        return;
    }
    while (i > 0u && (int32_t)(sim->rx_at[i - 1u] - at) > 0) {
        sim->rx[i] = sim->rx[i - 1u];
        sim->rx_at[i] = sim->rx_at[i - 1u];
        --i;
    }
    sim->rx[i] = byte;
    sim->rx_at[i] = at;
    ++sim->rx_count;
}

static void schedule_reply(sim_port_t *sim, sim_servo_t *s, uint32_t t_end, uint8_t error,
                           const uint8_t *params, size_t n)
{
    uint8_t pkt[DXL_MAX_PACKET];
    size_t len = dxl_build(pkt, sizeof pkt, s->id, error, params, n);
    size_t i;
    uint32_t t = t_end + s->return_delay_us;
    if (s->corrupt_next) {
        pkt[len - 1u] ^= 0x01u;
        s->corrupt_next = 0u;
    }
    for (i = 0; i < len; ++i) {
        t += sim->byte_us; /* a byte is readable once its stop bit is in */
        rx_insert(sim, pkt[i], t);
    }
}

static sim_servo_t *find(sim_port_t *sim, uint8_t id)
{
    int i;
    for (i = 0; i < sim->servo_count; ++i) {
        if (sim->servos[i].id == id && sim->servos[i].present) {
            return &sim->servos[i];
        }
    }
    return NULL;
}

static void servo_execute(sim_port_t *sim, const uint8_t *p, size_t len, uint32_t t_end)
{
    uint8_t id = p[2];
    uint8_t inst = p[4];
    const uint8_t *par = &p[5];
    size_t np = len - DXL_OVERHEAD;
    sim_servo_t *s;
    if (dxl_checksum(&p[2], len - 3u) != p[len - 1u]) {
        return; /* a real servo ignores a packet with a bad checksum */
    }
    if (inst == DXL_INST_SYNC_WRITE && id == DXL_ID_BROADCAST && np >= 2u) {
        size_t l = par[1];
        size_t at;
        for (at = 2u; at + 1u + l <= np; at += 1u + l) {
            sim_servo_t *t = find(sim, par[at]);
            if (t != NULL && (size_t)par[0] + l <= DXL_TABLE_SIZE) {
                memcpy(&t->table[par[0]], &par[at + 1u], l);
                ++t->packets_seen;
            }
        }
        return;
    }
    s = find(sim, id);
    if (s == NULL) {
        return;
    }
    ++s->packets_seen;
    if (inst == DXL_INST_PING) {
        schedule_reply(sim, s, t_end, 0u, NULL, 0u);
    } else if (inst == DXL_INST_READ && np == 2u) {
        if ((size_t)par[0] + par[1] > DXL_TABLE_SIZE) {
            schedule_reply(sim, s, t_end, DXL_ERR_RANGE, NULL, 0u);
        } else if (s->status_return_level >= 1u) {
            schedule_reply(sim, s, t_end, 0u, &s->table[par[0]], par[1]);
        }
    } else if (inst == DXL_INST_WRITE && np >= 2u) {
        if ((size_t)par[0] + np - 1u <= DXL_TABLE_SIZE) {
            memcpy(&s->table[par[0]], &par[1], np - 1u);
        }
        if (s->status_return_level >= 2u) {
            schedule_reply(sim, s, t_end, 0u, NULL, 0u);
        }
    }
}

/* Servos see the master's bytes one at a time, as their UARTs would. */
static void servo_receive(sim_port_t *sim, uint8_t byte, uint32_t t_end)
{
    if (sim->asm_len < 2u && byte != 0xFFu) {
        sim->asm_len = 0u;
        return;
    }
    sim->asm_buf[sim->asm_len++] = byte;
    if (sim->asm_len >= 4u && sim->asm_len == (size_t)sim->asm_buf[3] + 4u) {
        servo_execute(sim, sim->asm_buf, sim->asm_len, t_end);
        sim->asm_len = 0u;
    } else if (sim->asm_len >= DXL_MAX_PACKET) {
        sim->asm_len = 0u;
    }
}

static uint16_t port_write(void *ctx, const uint8_t *data, uint16_t len)
{
    sim_port_t *sim = (sim_port_t *)ctx;
    uint16_t n = (sim->max_write != 0u && len > sim->max_write) ? sim->max_write : len;
    uint16_t i;
    if (sim->asm_len == 0u && sim->packet_count < 256u) {
        sim->packet_start_times[sim->packet_count++] = sim->now;
    }
    if ((int32_t)(sim->tx_busy_until - sim->now) < 0) {
        sim->tx_busy_until = sim->now;
    }
    for (i = 0; i < n; ++i) {
        sim->tx_busy_until += sim->byte_us;
        if (sim->log_len < SIM_LOG_CAP) {
            sim->log[sim->log_len++] = data[i];
        }
        servo_receive(sim, data[i], sim->tx_busy_until);
    }
    return n;
}

static uint16_t port_read(void *ctx, uint8_t *buf, uint16_t cap)
{
    sim_port_t *sim = (sim_port_t *)ctx;
    uint16_t n = 0u;
    size_t i;
    while (n < cap && n < sim->rx_count && (int32_t)(sim->now - sim->rx_at[n]) >= 0) {
        buf[n] = sim->rx[n];
        ++n;
    }
    for (i = n; i < sim->rx_count; ++i) {
        sim->rx[i - n] = sim->rx[i];
        sim->rx_at[i - n] = sim->rx_at[i];
    }
    sim->rx_count -= n;
    return n;
}

static bool port_tx_complete(void *ctx)
{
    sim_port_t *sim = (sim_port_t *)ctx;
    return (int32_t)(sim->now - sim->tx_busy_until) >= 0;
}

static uint32_t port_now(void *ctx)
{
    return ((sim_port_t *)ctx)->now;
}

dxl_port_t sim_port(sim_port_t *sim)
{
    dxl_port_t p;
    p.ctx = sim;
    p.write = port_write;
    p.read = port_read;
    p.tx_complete = port_tx_complete;
    p.now_us = port_now;
    return p;
}

void sim_inject(sim_port_t *sim, const uint8_t *bytes, size_t len)
{
    size_t i;
    for (i = 0; i < len; ++i) {
        rx_insert(sim, bytes[i], sim->now);
    }
}

void sim_run(sim_port_t *sim, dxl_bus_t *bus, uint32_t duration_us, uint32_t step_us)
{
    uint32_t end = sim->now + duration_us;
    while ((int32_t)(end - sim->now) > 0) {
        dxl_poll(bus);
        sim->now += step_us;
    }
    dxl_poll(bus);
}
