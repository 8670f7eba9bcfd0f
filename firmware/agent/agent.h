/*
 * agent.h - the protocol side of a firmware, knowing nothing of the robot around it: framing
 * and CRC, the dispatcher and the handshake (proto), bounds-checked memory access (mem,
 * mem_cmd), the parameter registry (param, param_cmd), log, status, streaming and the cycle
 * scheduler they stamp their messages with (sched). C99, no heap, no floating point of its own.
 *
 * A firmware calls agent_init() with its platform (fw_platform.h), registers its own
 * parameters (param.h), cycle hooks and command tables, then per main-loop pass agent_poll()
 * and, when sched_cycle_due(), sched_run_cycle() followed by agent_cycle_end(); its timer
 * interrupt calls sched_timer_tick() every FW_CYCLE_PERIOD_US. docs/embedding.md walks
 * through it.
 */
#ifndef AGENT_H
#define AGENT_H

#include "fw_identity.h"
#include "fw_platform.h"

/* Install the platform and (re)start every agent module; registers the agent's own
 * parameters (core.log_level, core.status_period_ms) and requests. 0 on success, -1 (and
 * nothing started) if a required hook is missing. */
int agent_init(const fw_platform_t *platform);

/* Keep the uptime current and handle every byte the PC has sent. */
void agent_poll(void);

/* After a control cycle: report dropped frames, send STATUS when due, sample the streams. */
void agent_cycle_end(void);

/*
 * The whole main-loop share of the agent in one call, for a firmware that runs its control
 * cycle from the agent's scheduler (sched_add_hook): agent_poll(), then, if the timer raised
 * the cycle flag, sched_run_cycle() and agent_cycle_end(). 1 if a cycle ran, else 0.
 */
int agent_service(void);

/* A new PC connected (or the old one left): forget its SEQ, partial frame and streams. */
void agent_link_changed(void);

#endif /* AGENT_H */
