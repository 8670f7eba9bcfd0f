/*
 * Dynamixel protocol 1.0 packet builders and the status-packet parser (see dxl_packet.h).
 * The parser resynchronises on the FF FF header, so a reply preceded by line noise or a
 * late byte of an earlier reply is still found.
 */
#include "dxl_packet.h"

uint8_t dxl_checksum(const uint8_t *from_id, size_t count)
{
    unsigned sum = 0u;
    size_t i;
    for (i = 0u; i < count; ++i) {
        sum += from_id[i];
    }
    return (uint8_t)(~sum & 0xFFu);
}

size_t dxl_build(uint8_t *buf, size_t cap, uint8_t id, uint8_t instruction,
                 const uint8_t *params, size_t param_count)
{
    size_t total = param_count + DXL_OVERHEAD;
    size_t i;
    if (buf == NULL || id > DXL_ID_BROADCAST || total > cap || total > DXL_MAX_PACKET ||
        (param_count > 0u && params == NULL)) {
        return 0u;
    }
    buf[0] = 0xFFu;
    buf[1] = 0xFFu;
    buf[2] = id;
    buf[3] = (uint8_t)(param_count + 2u);
    buf[4] = instruction;
    for (i = 0u; i < param_count; ++i) {
        buf[5u + i] = params[i];
    }
    buf[total - 1u] = dxl_checksum(&buf[2], total - 3u);
    return total;
}

size_t dxl_build_ping(uint8_t *buf, size_t cap, uint8_t id)
{
    return dxl_build(buf, cap, id, DXL_INST_PING, NULL, 0u);
}

size_t dxl_build_read(uint8_t *buf, size_t cap, uint8_t id, uint8_t addr, uint8_t len)
{
    uint8_t params[2];
    /* A broadcast READ would make every servo answer at once: never valid. */
    if (id == DXL_ID_BROADCAST || len == 0u || len > DXL_MAX_PACKET - DXL_OVERHEAD) {
        return 0u;
    }
    params[0] = addr;
    params[1] = len;
    return dxl_build(buf, cap, id, DXL_INST_READ, params, 2u);
}

static size_t build_write_like(uint8_t *buf, size_t cap, uint8_t id, uint8_t instruction,
                               uint8_t addr, const uint8_t *data, size_t len)
{
    size_t total = len + 1u + DXL_OVERHEAD;
    size_t i;
    if (buf == NULL || data == NULL || len == 0u || total > cap || total > DXL_MAX_PACKET ||
        id > DXL_ID_BROADCAST) {
        return 0u;
    }
    /* Parameters are assembled in place: buf[5] is the address, the data follows. */
    buf[5] = addr;
    for (i = 0u; i < len; ++i) {
        buf[6u + i] = data[i];
    }
    return dxl_build(buf, cap, id, instruction, &buf[5], len + 1u);
}

size_t dxl_build_write(uint8_t *buf, size_t cap, uint8_t id, uint8_t addr,
                       const uint8_t *data, size_t len)
{
    return build_write_like(buf, cap, id, DXL_INST_WRITE, addr, data, len);
}

size_t dxl_build_reg_write(uint8_t *buf, size_t cap, uint8_t id, uint8_t addr,
                           const uint8_t *data, size_t len)
{
    return build_write_like(buf, cap, id, DXL_INST_REG_WRITE, addr, data, len);
}

size_t dxl_build_action(uint8_t *buf, size_t cap)
{
    return dxl_build(buf, cap, DXL_ID_BROADCAST, DXL_INST_ACTION, NULL, 0u);
}

size_t dxl_build_sync_write(uint8_t *buf, size_t cap, uint8_t addr, uint8_t data_len,
                            const uint8_t *ids, const uint8_t *data, size_t count)
{
    size_t params = 2u + count * ((size_t)data_len + 1u);
    size_t total = params + DXL_OVERHEAD;
    size_t i;
    size_t k;
    size_t at = 5u;
    if (buf == NULL || ids == NULL || data == NULL || data_len == 0u || count == 0u ||
        total > cap || total > DXL_MAX_PACKET) {
        return 0u;
    }
    for (i = 0u; i < count; ++i) {
        if (ids[i] > DXL_ID_MAX) {
            return 0u;
        }
    }
    buf[at++] = addr;
    buf[at++] = data_len;
    for (i = 0u; i < count; ++i) {
        buf[at++] = ids[i];
        for (k = 0u; k < data_len; ++k) {
            buf[at++] = data[i * data_len + k];
        }
    }
    return dxl_build(buf, cap, DXL_ID_BROADCAST, DXL_INST_SYNC_WRITE, &buf[5], params);
}

dxl_parse_result_t dxl_parse_status(const uint8_t *buf, size_t len, dxl_status_t *out,
                                    size_t *consumed)
{
    size_t start = 0u;
    size_t total;
    uint8_t length_field;
    size_t i;

    *consumed = 0u;
    /* Skip to the first FF FF whose ID byte is not another FF (FF FF FF ID is a valid start). */
    while (start + 1u < len) {
        if (buf[start] == 0xFFu && buf[start + 1u] == 0xFFu &&
            (start + 2u >= len || buf[start + 2u] != 0xFFu)) {
            break;
        }
        ++start;
    }
    if (start + 1u >= len) {
        /* Keep a trailing FF: it may be the first half of a header. */
        *consumed = (len > 0u && buf[len - 1u] == 0xFFu) ? len - 1u : len;
        return DXL_PARSE_INCOMPLETE;
    }
    if (start + 4u > len) {
        *consumed = start;
        return DXL_PARSE_INCOMPLETE;
    }
    length_field = buf[start + 3u];
    total = (size_t)length_field + 4u;
    if (length_field < 2u || total > DXL_MAX_PACKET) {
        *consumed = start + 4u;
        return DXL_PARSE_BAD_LENGTH;
    }
    if (start + total > len) {
        *consumed = start;
        return DXL_PARSE_INCOMPLETE;
    }
    *consumed = start + total;
    if (dxl_checksum(&buf[start + 2u], total - 3u) != buf[start + total - 1u]) {
        return DXL_PARSE_BAD_CHECKSUM;
    }
    out->id = buf[start + 2u];
    out->error = buf[start + 4u];
    out->param_count = (uint8_t)(length_field - 2u);
    for (i = 0u; i < out->param_count; ++i) {
        out->params[i] = buf[start + 5u + i];
    }
    return DXL_PARSE_OK;
}

uint16_t dxl_get_u16(const uint8_t *p)
{
    return (uint16_t)((unsigned)p[0] | ((unsigned)p[1] << 8));
}

void dxl_put_u16(uint8_t *p, uint16_t value)
{
    p[0] = (uint8_t)(value & 0xFFu);
    p[1] = (uint8_t)(value >> 8);
}
