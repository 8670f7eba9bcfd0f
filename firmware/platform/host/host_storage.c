/*
 * host_storage.c - file-backed storage (see host_storage.h).
 *
 * Writes go to a temporary file that is renamed over the old one, so a crash mid-save leaves
 * the previous image intact instead of a torn one.
 */
#define _POSIX_C_SOURCE 200809L
#include "host_storage.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "fw_platform.h"

static char storage_path[4096] FW_PROTECTED; /* a PC write must not redirect the file */

int host_storage_set_path(const char *path)
{
    if (path == NULL) {
        storage_path[0] = '\0';
        return 0;
    }
    if (strlen(path) + 5u > sizeof storage_path) { /* room for the ".tmp" suffix */
        storage_path[0] = '\0';
        return -1;
    }
    strcpy(storage_path, path);
    return 0;
}

static int in_bounds(uint32_t offset, size_t len)
{
    return offset <= HOST_STORAGE_SIZE && len <= HOST_STORAGE_SIZE - offset;
}

static int read_all(int fd, uint8_t *buf, size_t len, off_t offset)
{
    while (len > 0) {
        ssize_t n = pread(fd, buf, len, offset);
        if (n < 0 && errno == EINTR) {
            continue;
        }
        if (n <= 0) {
            return -1;
        }
        buf += n;
        len -= (size_t)n;
        offset += n;
    }
    return 0;
}

static int write_all(int fd, const uint8_t *buf, size_t len, off_t offset)
{
    while (len > 0) {
        ssize_t n = pwrite(fd, buf, len, offset);
        if (n < 0 && errno == EINTR) {
            continue;
        }
        if (n <= 0) {
            return -1;
        }
        buf += n;
        len -= (size_t)n;
        offset += n;
    }
    return 0;
}

int host_storage_read(uint32_t offset, uint8_t *buf, size_t len)
{
    int fd, rc;
    if (storage_path[0] == '\0' || !in_bounds(offset, len)) {
        return -1;
    }
    fd = open(storage_path, O_RDONLY | O_CLOEXEC);
    if (fd < 0) {
        return -1;
    }
    rc = read_all(fd, buf, len, (off_t)offset);
    close(fd);
    return rc;
}

int host_storage_write(uint32_t offset, const uint8_t *buf, size_t len)
{
    char tmp[sizeof storage_path + 8u];
    uint8_t old[HOST_STORAGE_SIZE];
    ssize_t old_len = 0;
    int fd, rc;

    if (storage_path[0] == '\0' || !in_bounds(offset, len)) {
        return -1;
    }
    /* Keep whatever lies outside the written range, as an EEPROM would. */
    fd = open(storage_path, O_RDONLY | O_CLOEXEC);
    if (fd >= 0) {
        old_len = pread(fd, old, sizeof old, 0);
        close(fd);
        if (old_len < 0) {
            return -1;
        }
    }
    snprintf(tmp, sizeof tmp, "%s.tmp", storage_path);
    fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (fd < 0) {
        return -1;
    }
    rc = write_all(fd, old, (size_t)old_len, 0);
    if (rc == 0) {
        rc = write_all(fd, buf, len, (off_t)offset);
    }
    if (rc == 0) {
        rc = fsync(fd);
    }
    if (close(fd) != 0) {
        rc = -1;
    }
    if (rc == 0) {
        rc = rename(tmp, storage_path);
    }
    if (rc != 0) {
        unlink(tmp);
        return -1;
    }
    return 0;
}
