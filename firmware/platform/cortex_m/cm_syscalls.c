/*
 * cm_syscalls.c - the C library's system hooks on a board without an operating system.
 *
 * newlib's vsnprintf (the core's log formatting) links against these; there is no heap (sbrk
 * always fails, so a stray malloc returns NULL instead of growing into the stack) and no files.
 */
#include <errno.h>
#include <stddef.h>
#include <stdint.h>

#undef errno
extern int errno;

void *_sbrk(ptrdiff_t increment);

void *_sbrk(ptrdiff_t increment)
{
    (void)increment;
    errno = ENOMEM;
    return (void *)-1;
}
