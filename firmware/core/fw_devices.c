/*
 * fw_devices.c - the one holder of the humanoid's devices in use (see fw_devices.h).
 */
#include "fw_devices.h"

#include "fw_platform.h"

/* Function pointers the PC must not redirect: protected like the agent's platform. */
const fw_devices_t *fw_devices_in_use FW_PROTECTED;

void fw_devices_install(const fw_devices_t *devices)
{
    fw_devices_in_use = devices;
}

const fw_devices_t *fw_devices(void)
{
    return fw_devices_in_use;
}
