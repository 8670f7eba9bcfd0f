/*
 * crc16.h - CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, not reflected, no final XOR),
 * the frame check of the PC protocol. "123456789" gives 0x29B1.
 */
#ifndef CRC16_H
#define CRC16_H

#include <stddef.h>
#include <stdint.h>

#define CRC16_INIT 0xFFFFu

/* Continue a CRC over more bytes; start with CRC16_INIT. */
uint16_t crc16_update(uint16_t crc, const uint8_t *data, size_t len);

/* The CRC of one buffer. */
uint16_t crc16_compute(const uint8_t *data, size_t len);

#endif /* CRC16_H */
