/*
 * fw_platform.c - the one holder of the platform in use (see fw_platform.h).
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
