/*
 * log.h - printf-like log messages to the PC (LOG 0xE0), filtered by a level the PC sets.
 *
 * Messages are formatted into a fixed buffer (vsnprintf, no heap) and truncated if too long,
 * then sent at once; if the link's TX buffer is full the message is counted as dropped by the
 * protocol layer rather than delaying the control cycle.
 */
#ifndef LOG_H
#define LOG_H

#include <stdint.h>

typedef enum {
    LOG_LEVEL_DEBUG = 0,
    LOG_LEVEL_INFO = 1,
    LOG_LEVEL_WARNING = 2,
    LOG_LEVEL_ERROR = 3,
    LOG_LEVEL_OFF = 4
} log_level_t;

/* Messages below this level are not sent; backs the parameter core.log_level. */
extern uint8_t log_level;

/* Reset the level to info, register core.log_level and SET_LOG_LEVEL (after proto_init). */
void log_init(void);

#if defined(__GNUC__)
#define LOG_PRINTF_CHECK __attribute__((format(printf, 2, 3)))
#else
#define LOG_PRINTF_CHECK
#endif

void log_printf(log_level_t level, const char *fmt, ...) LOG_PRINTF_CHECK;

#endif /* LOG_H */
