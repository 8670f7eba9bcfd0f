/*
 * fw_devices.h - the humanoid's devices a platform provides besides the agent's platform
 * (fw_platform.h): the servo buses the Dynamixel masters drive and the ADC the IMU reads.
 *
 * A platform fills one fw_devices_t and hands it to fw_init() with its fw_platform_t; the
 * robot layer reaches it through fw_devices(). Every hook must be non-NULL, and like the
 * agent's hooks they are called from the main loop, except adc_read, which the platform's ADC
 * interrupt reaches through robot_adc_sample().
 */
#ifndef FW_DEVICES_H
#define FW_DEVICES_H

#include <stddef.h>
#include <stdint.h>

typedef struct {
    /* Servo buses (half-duplex byte streams), driven by the Dynamixel driver. */
    unsigned (*bus_count)(void);
    size_t (*bus_write)(unsigned bus, const uint8_t *buf, size_t n);
    size_t (*bus_read)(unsigned bus, uint8_t *buf, size_t max);
    int (*bus_busy)(unsigned bus); /* non-zero while a transmission is still on the wire */

    /* Raw ADC sample of one channel (gyros, accelerometers). */
    uint16_t (*adc_read)(unsigned channel);
} fw_devices_t;

/* The devices fw_init() installed (a unit test may install its own); NULL before. */
void fw_devices_install(const fw_devices_t *devices);
const fw_devices_t *fw_devices(void);

#endif /* FW_DEVICES_H */
