/*
 * fw_errors.h - the status codes of the PC protocol (docs/protocol.md, "Error codes").
 *
 * The same numbers travel in every reply's STATUS byte, so the modules that do the work
 * (memory access, parameters) return them directly and the dispatcher never translates.
 */
#ifndef FW_ERRORS_H
#define FW_ERRORS_H

typedef enum {
    FW_OK = 0,
    FW_E_UNKNOWN_COMMAND = 1,
    FW_E_BAD_LENGTH = 2,
    FW_E_BAD_CRC = 3,
    FW_E_OUT_OF_RANGE = 4,
    FW_E_READ_ONLY = 5,
    FW_E_BUSY = 6,
    FW_E_BAD_VALUE = 7,
    FW_E_UNKNOWN_PARAM = 8,
    FW_E_STORAGE_ERROR = 9,
    FW_E_TOO_LARGE = 10,
    FW_E_OVER_BUDGET = 11
} fw_status_t;

#endif /* FW_ERRORS_H */
