/*
 * fw_app.h - the robot's modules above the portable core, started by every firmware image.
 *
 * Each platform's start-up calls fw_init() (the core: protocol, parameters, scheduler) and then
 * fw_app_init(), which initialises the robot layer and the motion modules and registers their
 * control-cycle hooks in cycle order. Keeping this list in one place means the simulator, the
 * POSIX program and the MCU image run exactly the same modules in the same order.
 */
#ifndef FW_APP_H
#define FW_APP_H

/* Initialise every application module (again, on a restart) and register its cycle hooks. */
void fw_app_init(void);

#endif /* FW_APP_H */
