/*
 * agent.h - the protocol side of a firmware, humanoid-free: framing and CRC, the dispatcher
 * and the handshake (proto), bounds-checked memory access (mem, mem_cmd), the parameter
 * registry (param, param_cmd), log, status, streaming and the cycle scheduler they stamp their
 * messages with (sched).
 *
 * A firmware calls agent_init() with its platform, registers its own parameters, cycle hooks
 * and command tables, then per main-loop pass agent_poll() and, when sched_cycle_due(),
 * sched_run_cycle() followed by agent_cycle_end(). It defines fw_identity (fw_identity.h).
 */
#ifndef AGENT_H
#define AGENT_H

#include "fw_platform.h"

/* Install the platform and (re)start every agent module; registers the agent's own
 * parameters (core.log_level, core.status_period_ms) and requests. */
void agent_init(const fw_platform_t *platform);

/* Keep the uptime current and handle every byte the PC has sent. */
void agent_poll(void);

/* After a control cycle: report dropped frames, send STATUS when due, sample the streams. */
void agent_cycle_end(void);

/* A new PC connected (or the old one left): forget its SEQ, partial frame and streams. */
void agent_link_changed(void);

#endif /* AGENT_H */
