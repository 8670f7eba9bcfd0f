/*
 * agent.c - start-up and main-loop steps of the agent's modules, in their one right order
 * (see agent.h).
 */
#include "agent.h"

#include "log.h"
#include "mem.h"
#include "mem_cmd.h"
#include "param.h"
#include "param_cmd.h"
#include "proto.h"
#include "sched.h"
#include "status.h"
#include "stream.h"

int agent_init(const fw_platform_t *platform)
{
    if (!fw_platform_usable(platform)) {
        return -1;
    }
    fw_platform_install(platform);
    sched_init();
    (void)mem_init();
    param_init();
    proto_init();
    /* The protocol's requests: memory and parameters here, the rest from their modules' init. */
    (void)mem_cmd_init();
    (void)param_cmd_init();
    log_init();
    status_init();
    stream_init();
    return 0;
}

void agent_poll(void)
{
    sched_update_uptime();
    proto_poll();
}

void agent_cycle_end(void)
{
    proto_cycle();
    status_cycle();
    /* Not a sched hook: the firmware registers its hooks after agent_init(), and the samples
     * must see the values of this cycle's last hook, so they are taken here. */
    stream_cycle();
}

int agent_service(void)
{
    agent_poll();
    if (!sched_cycle_due()) {
        return 0;
    }
    sched_run_cycle();
    agent_cycle_end();
    return 1;
}

void agent_link_changed(void)
{
    proto_link_reset();
    stream_reset(); /* a new PC does not know the old one's streams */
}
