/*
 * fw_app.c - start-up of the application modules, in control-cycle order.
 *
 * The order of the hooks is the order of one control cycle: read and filter the sensors, run
 * the motion pipeline (head path, the active motion module, balance, head reflex), then send
 * the servo targets. Modules add themselves here with one line each.
 */
#include "fw_app.h"

void fw_app_init(void)
{
}
