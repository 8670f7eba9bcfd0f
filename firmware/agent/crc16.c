/*
 * crc16.c - bitwise CRC-16/CCITT-FALSE.
 *
 * Bitwise rather than table-driven: frames are at most about a kilobyte and the PC link is
 * slow next to the CPU, so 512 bytes of table in flash would buy nothing measurable.
 */
#include "crc16.h"

uint16_t crc16_update(uint16_t crc, const uint8_t *data, size_t len)
{
    size_t i;
    int bit;
    for (i = 0; i < len; i++) {
        crc ^= (uint16_t)((uint16_t)data[i] << 8);
        for (bit = 0; bit < 8; bit++) {
            crc = (crc & 0x8000u) ? (uint16_t)((crc << 1) ^ 0x1021u) : (uint16_t)(crc << 1);
        }
    }
    return crc;
}

uint16_t crc16_compute(const uint8_t *data, size_t len)
{
    return crc16_update(CRC16_INIT, data, len);
}
