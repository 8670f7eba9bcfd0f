/*
 * sched.h - the 10 ms control-cycle scheduler: timer flag, overruns, cycle statistics.
 *
 * As in the thesis firmware, the platform's periodic timer interrupt only sets a flag and the
 * main loop runs the control cycle when it finds the flag set. If the timer finds the flag still
 * set, the previous cycle has not even started yet: that is an overrun, it is counted, and the
 * tick is dropped so the loop catches up instead of queueing cycles.
 *
 * The statistics live in a global so that the workbench can also read them straight from memory.
 */
#ifndef SCHED_H
#define SCHED_H

#include <stdint.h>

#include "fw_platform.h"

typedef struct {
    uint32_t cycle_counter;  /* control cycles run since start */
    uint32_t last_cycle_ns;  /* compute time of the last cycle */
    uint32_t max_cycle_ns;   /* largest compute time since start */
    uint32_t overruns;       /* ticks that found the flag still set */
    uint32_t uptime_ms;      /* target time since start */
} sched_stats_t;

typedef void (*sched_hook_t)(void);

extern volatile sched_stats_t sched_stats;
extern volatile uint8_t sched_timer_flag;

void sched_init(void);

/* Called by the platform's timer interrupt once per FW_CYCLE_PERIOD_US. */
void sched_timer_tick(void);

/* Main loop: non-zero (and the flag cleared) if a cycle is due. */
int sched_cycle_due(void);

/* Non-zero if a cycle is due, the flag left as it is (for work that should give way to it). */
int sched_cycle_waiting(void);

/* Add a function the control cycle calls; 0 on success, -1 if the hook table is full. */
int sched_add_hook(sched_hook_t hook);

/* Run one control cycle: every hook in order, timed with the platform's clock. */
void sched_run_cycle(void);

/* Keep uptime_ms current; call often (at least once per 2^32 us of target time). */
void sched_update_uptime(void);

#endif /* SCHED_H */
