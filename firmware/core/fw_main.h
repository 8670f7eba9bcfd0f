/*
 * fw_main.h - firmware start-up and the main loop's body.
 *
 * A platform calls fw_init() once with its hooks (the agent's platform and the humanoid's
 * devices), fw_app_init() and fw_start(), then fw_poll() forever (and, from its timer
 * interrupt, sched_timer_tick()). fw_init() sets every module's state explicitly, so calling it
 * again restarts the firmware from scratch; the simulator relies on that to run many fresh
 * robots in one process.
 */
#ifndef FW_MAIN_H
#define FW_MAIN_H

#include <stdint.h>

#include "fw_devices.h"
#include "fw_identity.h"
#include "fw_platform.h"
#include "status.h"

/* System state, one bit (or small field) per condition, for masked writes from the PC. */
typedef struct {
    unsigned torque_on : 1;
    unsigned estop : 1;
    unsigned calibrating : 1;
    unsigned link_up : 1;
    unsigned mode : 3;
} fw_flags_t;

extern volatile fw_flags_t fw_flags;

/* fw_active_module, the ID of the active motion module the motion framework sets, is the
 * agent's (status.h): it is a field of the STATUS record. */

/* Heartbeat LED state, toggled every core.led_blink_ms. */
extern volatile uint8_t fw_led_on;

/* Start (or restart) the core: 0 on success, -1 if the platform or devices are incomplete. */
int fw_init(const fw_platform_t *platform, const fw_devices_t *devices);

/*
 * Finish start-up once the application modules have registered their parameters
 * (fw_app_init): load the stored parameters and log the start. Platforms call, in order,
 * fw_init(), fw_app_init(), fw_start().
 */
void fw_start(void);

/* One main-loop iteration: handle all PC bytes present, run the control cycle if it is due. */
void fw_poll(void);

/* The PC link came up or went down (a TCP client connected, say). */
void fw_link_changed(int up);

#endif /* FW_MAIN_H */
