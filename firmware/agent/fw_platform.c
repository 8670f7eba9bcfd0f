/*
 * fw_platform.c - the one holder of the platform in use and the fallbacks of its optional
 * hooks (see fw_platform.h).
 */
#include "fw_platform.h"

/* Not static, so the workbench (and its tests) can read it by name from memory. */
const fw_platform_t *fw_platform_in_use FW_PROTECTED;

void fw_platform_install(const fw_platform_t *platform)
{
    fw_platform_in_use = platform;
}

const fw_platform_t *fw_platform(void)
{
    return fw_platform_in_use;
}

int fw_platform_usable(const fw_platform_t *platform)
{
    return platform != 0 && platform->time_us != 0 && platform->pc_read != 0 &&
           platform->pc_write != 0 && platform->pc_tx_space != 0;
}

void fw_platform_lock(void)
{
    if (fw_platform_in_use->irq_lock != 0) {
        fw_platform_in_use->irq_lock();
    }
}

void fw_platform_unlock(void)
{
    if (fw_platform_in_use->irq_unlock != 0) {
        fw_platform_in_use->irq_unlock();
    }
}

uint32_t fw_platform_clock_ns(void)
{
    if (fw_platform_in_use->clock_ns != 0) {
        return fw_platform_in_use->clock_ns();
    }
    /* Wraps every 4.3 s instead of 71 min: harmless, cycle times are short differences. */
    return fw_platform_in_use->time_us() * 1000u;
}
