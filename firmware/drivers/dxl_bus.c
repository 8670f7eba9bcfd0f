/*
 * The Dynamixel bus master's state machine (see dxl_bus.h): IDLE -> TX -> (RX) -> IDLE.
 * Every transition is taken inside dxl_poll(), so the master works the same whether the port
 * is a UART driven by interrupts, a POSIX serial line or the simulator's emulated bus.
 */
#include "dxl_bus.h"

#include <string.h>

#define COUNT(bus, field)            \
    do {                             \
        ++(bus)->total.field;        \
        ++(bus)->this_cycle.field;   \
    } while (0)

dxl_config_t dxl_default_config(void)
{
    dxl_config_t c;
    c.status_return_level = 1u;
    c.byte_time_us = 10u;
    /* The RX default return delay is 500 us (250 units of 2 us); robots usually lower it, but a
     * master must not give up before a factory-set servo could answer. */
    c.reply_timeout_us = 600u;
    return c;
}

static void ring_init(dxl_ring_t *ring, uint8_t capacity)
{
    ring->capacity = capacity;
    ring->head = 0u;
    ring->count = 0u;
}

static bool ring_push(dxl_ring_t *ring, const dxl_packet_t *pkt)
{
    uint8_t slot;
    if (ring->count >= ring->capacity) {
        return false;
    }
    slot = (uint8_t)((ring->head + ring->count) % ring->capacity);
    ring->items[slot] = *pkt;
    ++ring->count;
    return true;
}

static bool ring_pop(dxl_ring_t *ring, dxl_packet_t *out)
{
    if (ring->count == 0u) {
        return false;
    }
    *out = ring->items[ring->head];
    ring->head = (uint8_t)((ring->head + 1u) % ring->capacity);
    --ring->count;
    return true;
}

void dxl_bus_init(dxl_bus_t *bus, const dxl_port_t *port, const dxl_config_t *config)
{
    /* memset, not a zero struct copy: the struct is kilobytes and MCU stacks are small. */
    memset(bus, 0, sizeof *bus);
    bus->port = *port;
    bus->config = (config != NULL) ? *config : dxl_default_config();
    ring_init(&bus->control, (uint8_t)DXL_CONTROL_QUEUE_LEN);
    ring_init(&bus->query, (uint8_t)DXL_QUERY_QUEUE_LEN);
    bus->state = DXL_STATE_IDLE;
}

int dxl_bus_add_servo(dxl_bus_t *bus, uint8_t id)
{
    uint8_t i;
    if (id > DXL_ID_MAX || bus->servo_count >= DXL_MAX_SERVOS) {
        return -1;
    }
    for (i = 0u; i < bus->servo_count; ++i) {
        if (bus->servos[i].id == id) {
            return -1;
        }
    }
    bus->servos[bus->servo_count].id = id;
    return (int)bus->servo_count++;
}

dxl_servo_t *dxl_bus_servo(dxl_bus_t *bus, uint8_t id)
{
    uint8_t i;
    for (i = 0u; i < bus->servo_count; ++i) {
        if (bus->servos[i].id == id) {
            return &bus->servos[i];
        }
    }
    return NULL;
}

bool dxl_packet_from_bytes(const dxl_bus_t *bus, dxl_packet_t *pkt, const uint8_t *bytes,
                           size_t len)
{
    size_t i;
    uint8_t instruction;
    uint8_t level = bus->config.status_return_level;
    if (bytes == NULL || len < DXL_OVERHEAD || len > DXL_MAX_PACKET || bytes[0] != 0xFFu ||
        bytes[1] != 0xFFu || (size_t)bytes[3] + 4u != len ||
        dxl_checksum(&bytes[2], len - 3u) != bytes[len - 1u]) {
        return false;
    }
    for (i = 0u; i < len; ++i) {
        pkt->bytes[i] = bytes[i];
    }
    pkt->len = (uint8_t)len;
    pkt->id = bytes[2];
    pkt->read_addr = 0u;
    pkt->reply_len = 0u;
    instruction = bytes[4];
    if (pkt->id == DXL_ID_BROADCAST) {
        return true; /* broadcasts are never answered */
    }
    if (instruction == DXL_INST_PING) {
        pkt->reply_len = (uint8_t)DXL_OVERHEAD;
    } else if (instruction == DXL_INST_READ) {
        if (len != DXL_OVERHEAD + 2u) {
            return false;
        }
        pkt->read_addr = bytes[5];
        if (level >= 1u) {
            if ((size_t)bytes[6] + DXL_OVERHEAD > DXL_MAX_PACKET) {
                return false;
            }
            pkt->reply_len = (uint8_t)(bytes[6] + DXL_OVERHEAD);
        }
    } else if (level >= 2u) {
        pkt->reply_len = (uint8_t)DXL_OVERHEAD;
    }
    return true;
}

static bool queue(dxl_bus_t *bus, dxl_ring_t *ring, const dxl_packet_t *pkt)
{
    dxl_packet_t checked;
    if (pkt == NULL || !dxl_packet_from_bytes(bus, &checked, pkt->bytes, pkt->len)) {
        return false;
    }
    if (!ring_push(ring, &checked)) {
        COUNT(bus, queue_full);
        return false;
    }
    return true;
}

bool dxl_queue_control(dxl_bus_t *bus, const dxl_packet_t *pkt)
{
    return queue(bus, &bus->control, pkt);
}

bool dxl_queue_query(dxl_bus_t *bus, const dxl_packet_t *pkt)
{
    return queue(bus, &bus->query, pkt);
}

static bool queue_built(dxl_bus_t *bus, dxl_ring_t *ring, dxl_packet_t *pkt, size_t len)
{
    if (len == 0u) {
        return false;
    }
    pkt->len = (uint8_t)len;
    return queue(bus, ring, pkt);
}

bool dxl_control_sync_write(dxl_bus_t *bus, uint8_t addr, uint8_t data_len, const uint8_t *ids,
                            const uint8_t *data, size_t count)
{
    dxl_packet_t pkt;
    size_t len = dxl_build_sync_write(pkt.bytes, sizeof pkt.bytes, addr, data_len, ids, data,
                                      count);
    return queue_built(bus, &bus->control, &pkt, len);
}

bool dxl_control_write(dxl_bus_t *bus, uint8_t id, uint8_t addr, const uint8_t *data,
                       size_t len)
{
    dxl_packet_t pkt;
    size_t n = dxl_build_write(pkt.bytes, sizeof pkt.bytes, id, addr, data, len);
    return queue_built(bus, &bus->control, &pkt, n);
}

bool dxl_query_read(dxl_bus_t *bus, uint8_t id, uint8_t addr, uint8_t len)
{
    dxl_packet_t pkt;
    size_t n = dxl_build_read(pkt.bytes, sizeof pkt.bytes, id, addr, len);
    return queue_built(bus, &bus->query, &pkt, n);
}

bool dxl_query_ping(dxl_bus_t *bus, uint8_t id)
{
    dxl_packet_t pkt;
    size_t n = dxl_build_ping(pkt.bytes, sizeof pkt.bytes, id);
    return queue_built(bus, &bus->query, &pkt, n);
}

void dxl_bus_set_autopoll(dxl_bus_t *bus, uint8_t addr, uint8_t len)
{
    bus->autopoll_enabled = (uint8_t)(len > 0u);
    bus->autopoll_addr = addr;
    bus->autopoll_len = len;
    bus->autopoll_next = 0u;
}

static bool next_autopoll(dxl_bus_t *bus, dxl_packet_t *out)
{
    size_t n;
    if (!bus->autopoll_enabled || bus->servo_count == 0u) {
        return false;
    }
    if (bus->autopoll_next >= bus->servo_count) {
        bus->autopoll_next = 0u;
    }
    n = dxl_build_read(out->bytes, sizeof out->bytes, bus->servos[bus->autopoll_next].id,
                       bus->autopoll_addr, bus->autopoll_len);
    bus->autopoll_next = (uint8_t)((bus->autopoll_next + 1u) % bus->servo_count);
    return n > 0u && dxl_packet_from_bytes(bus, out, out->bytes, n);
}

static void drain_stray_bytes(dxl_bus_t *bus)
{
    uint8_t scratch[16];
    uint16_t got;
    /* Bounded: a babbling line must not keep the master here forever. */
    int rounds = 8;
    do {
        got = bus->port.read(bus->port.ctx, scratch, (uint16_t)sizeof scratch);
        bus->total.stray_bytes += got;
        bus->this_cycle.stray_bytes += got;
    } while (got > 0u && --rounds > 0);
}

static bool start_next(dxl_bus_t *bus)
{
    /* Control first: queries only use time the control ring leaves free. */
    if (ring_pop(&bus->control, &bus->current)) {
        bus->current_is_query = 0u;
        COUNT(bus, control_sent);
    } else if (ring_pop(&bus->query, &bus->current) || next_autopoll(bus, &bus->current)) {
        bus->current_is_query = 1u;
        COUNT(bus, queries_sent);
    } else {
        return false;
    }
    drain_stray_bytes(bus);
    bus->tx_done_bytes = 0u;
    bus->rx_len = 0u;
    bus->state = DXL_STATE_TX;
    return true;
}

static void finish(dxl_bus_t *bus)
{
    bus->state = DXL_STATE_IDLE;
}

static void on_timeout(dxl_bus_t *bus)
{
    dxl_servo_t *servo = dxl_bus_servo(bus, bus->current.id);
    COUNT(bus, timeouts);
    if (servo != NULL) {
        ++servo->timeouts;
    }
    finish(bus);
}

static void on_corrupt(dxl_bus_t *bus)
{
    dxl_servo_t *servo = dxl_bus_servo(bus, bus->current.id);
    COUNT(bus, corrupt);
    if (servo != NULL) {
        ++servo->corrupt;
    }
    finish(bus);
}

static void store_reply(dxl_bus_t *bus, dxl_servo_t *servo, const dxl_status_t *status,
                        bool full)
{
    uint8_t i;
    uint8_t addr = bus->current.read_addr;
    servo->seen = 1u;
    servo->last_error = status->error;
    servo->error_bits_seen = (uint8_t)(servo->error_bits_seen | status->error);
    ++servo->replies;
    servo->last_reply_us = bus->port.now_us(bus->port.ctx);
    if (bus->current.bytes[4] != DXL_INST_READ || !full) {
        return;
    }
    for (i = 0u; i < status->param_count && (size_t)addr + i < DXL_TABLE_SIZE; ++i) {
        servo->table[addr + i] = status->params[i];
    }
    /* Decoded copies of the values the firmware uses, when this read covered them. */
    if (addr <= DXL_ADDR_PRESENT_POSITION &&
        (size_t)addr + status->param_count >= DXL_ADDR_PRESENT_POSITION + 2u) {
        servo->present_position = dxl_get_u16(&servo->table[DXL_ADDR_PRESENT_POSITION]);
    }
    if (addr <= DXL_ADDR_PRESENT_SPEED &&
        (size_t)addr + status->param_count >= DXL_ADDR_PRESENT_SPEED + 2u) {
        servo->present_speed = dxl_get_u16(&servo->table[DXL_ADDR_PRESENT_SPEED]);
    }
    if (addr <= DXL_ADDR_PRESENT_LOAD &&
        (size_t)addr + status->param_count >= DXL_ADDR_PRESENT_LOAD + 2u) {
        servo->present_load = dxl_get_u16(&servo->table[DXL_ADDR_PRESENT_LOAD]);
    }
}

static void step_tx(dxl_bus_t *bus)
{
    if (bus->tx_done_bytes < bus->current.len) {
        uint16_t left = (uint16_t)(bus->current.len - bus->tx_done_bytes);
        uint16_t sent = bus->port.write(bus->port.ctx, &bus->current.bytes[bus->tx_done_bytes],
                                        left);
        if (sent > left) {
            sent = left; /* a port reporting more than asked must not push us past the end */
        }
        bus->tx_done_bytes = (uint8_t)(bus->tx_done_bytes + sent);
    }
    if (bus->tx_done_bytes < bus->current.len || !bus->port.tx_complete(bus->port.ctx)) {
        return;
    }
    if (bus->current.reply_len == 0u) {
        finish(bus);
        return;
    }
    bus->rx_started_us = bus->port.now_us(bus->port.ctx);
    bus->rx_deadline_us = (uint32_t)bus->current.reply_len * bus->config.byte_time_us +
                          bus->config.reply_timeout_us;
    bus->state = DXL_STATE_RX;
}

static void step_rx(dxl_bus_t *bus)
{
    dxl_status_t status;
    size_t consumed;
    dxl_parse_result_t result;
    uint16_t room = (uint16_t)(sizeof bus->rx_buf - bus->rx_len);
    uint32_t elapsed;

    if (room > 0u) {
        bus->rx_len = (uint8_t)(bus->rx_len +
                                bus->port.read(bus->port.ctx, &bus->rx_buf[bus->rx_len], room));
    }
    result = dxl_parse_status(bus->rx_buf, bus->rx_len, &status, &consumed);
    if (result == DXL_PARSE_OK) {
        dxl_servo_t *servo = dxl_bus_servo(bus, bus->current.id);
        bool full = (size_t)status.param_count + DXL_OVERHEAD == bus->current.reply_len;
        /* A servo that refuses an instruction answers with error bits and no parameters:
         * that is an answer, not corruption. */
        if (status.id != bus->current.id || (!full && status.error == 0u)) {
            on_corrupt(bus);
            return;
        }
        COUNT(bus, replies);
        if (bus->current_is_query) {
            COUNT(bus, queries_answered);
        }
        if (servo != NULL) {
            store_reply(bus, servo, &status, full);
        }
        finish(bus);
        return;
    }
    if (result != DXL_PARSE_INCOMPLETE || bus->rx_len >= sizeof bus->rx_buf) {
        on_corrupt(bus);
        return;
    }
    elapsed = (uint32_t)(bus->port.now_us(bus->port.ctx) - bus->rx_started_us);
    if (elapsed > bus->rx_deadline_us) {
        /* Bytes that arrived but never formed a valid packet are a corrupt reply; silence is a
         * timeout. Either way the bus moves on. */
        if (bus->rx_len > 0u) {
            on_corrupt(bus);
        } else {
            on_timeout(bus);
        }
    }
}

void dxl_poll(dxl_bus_t *bus)
{
    if (bus->state == DXL_STATE_TX) {
        step_tx(bus);
    } else if (bus->state == DXL_STATE_RX) {
        step_rx(bus);
    }
    if (bus->state == DXL_STATE_IDLE && start_next(bus)) {
        step_tx(bus);
    }
}

void dxl_cycle_begin(dxl_bus_t *bus)
{
    dxl_counters_t zero = {0};
    bus->last_cycle = bus->this_cycle;
    bus->this_cycle = zero;
}

bool dxl_bus_idle(const dxl_bus_t *bus)
{
    return bus->state == DXL_STATE_IDLE && bus->control.count == 0u && bus->query.count == 0u;
}
