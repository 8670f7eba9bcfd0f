/*
 * motion.c - the module framework and the pipeline of one control cycle (see motion.h).
 *
 * Take-over rule: a request only sets motion_state.requested and tells the active module to
 * stop; each cycle the framework asks the active module whether it is stable and switches
 * only then, handing the new module the current targets so that it starts where the old one
 * ended. Requesting the active module again cancels a pending change.
 */
#include "motion.h"

#include <string.h>

#include "attitude.h"
#include "balance.h"
#include "fw_main.h"
#include "head_path.h"
#include "head_reflex.h"
#include "log.h"
#include "motion_cmd.h"
#include "motion_io.h"
#include "sched.h"
#include "special_action.h"
#include "stand.h"
#include "walk.h"


motion_state_t motion_state;
float motion_targets[JOINT_COUNT];

static const motion_module_t *const motion_modules[MOTION_MODULE_COUNT] = {
    0, &stand_module, &walk_module, &sa_module,
};

void motion_standing_pose(float *t)
{
    /* The robot layer owns the pose (robot.stand_knee_bend_deg), so that tuning the parameter
     * moves what the Stand module holds, not only the pose before any module ran. */
    motion_io_standing_pose(t);
}

/* The module table entry of id, 0 for none: motion_state is a global the PC may write, so an
 * id read back from it is checked before it indexes the table. */
static const motion_module_t *module_of(uint8_t id)
{
    return id < MOTION_MODULE_COUNT ? motion_modules[id] : 0;
}

static void activate(uint8_t id)
{
    motion_state.active = id;
    motion_state.requested = id;
    motion_state.switches++;
    fw_active_module = id;
    if (module_of(id) != 0) {
        module_of(id)->init(motion_targets);
    }
}

void motion_reset(void)
{
    memset(&motion_state, 0, sizeof motion_state);
    motion_standing_pose(motion_targets);
    memset(&motion_out, 0, sizeof motion_out);
    memcpy(motion_out.joint_target, motion_targets, sizeof motion_targets);
    motion_in.accel_g[2] = 1.0f;
    walk_reset();
    memset(&sa_state, 0, sizeof sa_state);
    sa_state.playing = SA_NONE;
    head_path_reset();
    balance_reset();
    attitude_reset();
    head_reflex_reset();
    activate(MOTION_STAND);
    motion_state.switches = 0;
}

unsigned motion_register_params(void)
{
    return stand_register_params() + walk_register_params() + balance_register_params() +
           attitude_register_params() + head_reflex_register_params();
}

void motion_init(void)
{
    unsigned refused = motion_register_params();
    if (refused != 0u) {
        /* The registry is full (FW_PARAM_MAX): those tunables keep 0 and cannot be tuned. */
        log_printf(LOG_LEVEL_ERROR, "motion: %u parameters not registered", refused);
    }
    motion_reset();
    motion_cmd_init();
    (void)sched_add_hook(motion_cycle);
}

int motion_request(uint8_t module)
{
    if (module >= MOTION_MODULE_COUNT || motion_state.estop) {
        return -1;
    }
    if (module != motion_state.requested) {
        motion_state.requested = module;
        if (module != motion_state.active && module_of(motion_state.active) != 0) {
            module_of(motion_state.active)->request_stop();
        }
    }
    return 0;
}

void motion_emergency_stop(void)
{
    fw_flags.estop = 1;
    fw_flags.torque_on = 0;
    motion_state.estop = 1;
    motion_state.active = MOTION_NONE;
    motion_state.requested = MOTION_NONE;
    fw_active_module = MOTION_NONE;
    walk_reset();
}

void motion_set_torque(uint8_t on)
{
    fw_flags.torque_on = on ? 1u : 0u;
    if (on && motion_state.estop) {
        /* Torque back after an emergency stop: start from where the joints really are. */
        fw_flags.estop = 0;
        motion_state.estop = 0;
        memcpy(motion_targets, motion_in.joint_present, sizeof motion_targets);
        activate(MOTION_STAND);
    }
}

static void run_active_module(void)
{
    motion_frame_t frame;
    const motion_module_t *m;
    if (motion_state.active >= MOTION_MODULE_COUNT) {
        /* A memory write put a module number there that names no module: run none. */
        log_printf(LOG_LEVEL_WARNING, "motion: active module %u is not a module; none runs",
                   (unsigned)motion_state.active);
        motion_state.active = MOTION_NONE;
        fw_active_module = MOTION_NONE;
    }
    if (motion_state.requested >= MOTION_MODULE_COUNT) {
        log_printf(LOG_LEVEL_WARNING, "motion: requested module %u is not a module; request dropped",
                   (unsigned)motion_state.requested);
        motion_state.requested = motion_state.active;
    }
    if (motion_state.restart && module_of(motion_state.active) != 0 &&
        module_of(motion_state.active)->stable()) {
        motion_state.restart = 0;
        activate(motion_state.active);
    }
    if (motion_state.requested != motion_state.active) {
        m = module_of(motion_state.active);
        if (m == 0 || m->stable()) {
            activate(motion_state.requested);
        }
    }
    m = module_of(motion_state.active);
    frame.targets = motion_targets;
    frame.support = SUPPORT_NONE;
    frame.head_override = 0;
    if (m != 0) {
        m->process(&frame);
    }
    motion_state.support = (uint8_t)frame.support;
    motion_state.head_override = frame.head_override;
    if (motion_state.active == MOTION_WALK) {
        motion_state.phase = walk_state.phase;
    } else if (motion_state.active == MOTION_SPECIAL) {
        motion_state.phase = sa_state.player.state;
    } else if (motion_state.active == MOTION_STAND) {
        motion_state.phase = stand_state.progress >= 1.0f ? 1u : 0u;
    } else {
        motion_state.phase = 0;
    }
}

void motion_cycle(void)
{
    float *out = motion_out.joint_target;
    motion_state.cycles++;
    motion_io_read();
    attitude_update(motion_in.gyro_rad_s, motion_in.accel_g, MOTION_DT_S);
    if (fw_flags.estop && !motion_state.estop) {
        motion_emergency_stop(); /* also when the PC set the flag by a masked write */
    }
    if (motion_state.estop) {
        /* No module runs: follow the measured pose so that torque-on does not jerk. */
        memcpy(out, motion_in.joint_present, sizeof motion_out.joint_target);
        motion_io_write();
        return;
    }
    head_path_process(motion_targets);
    run_active_module();
    memcpy(out, motion_targets, sizeof motion_out.joint_target);
    {
        balance_input_t in;
        in.roll_rate = attitude_state.rate[0];
        in.pitch_rate = attitude_state.rate[1];
        in.roll = attitude_state.roll;
        in.pitch = attitude_state.pitch;
        in.ankle_roll_load = motion_in.joint_load[JOINT_LEFT_ANKLE_ROLL] +
                             motion_in.joint_load[JOINT_RIGHT_ANKLE_ROLL];
        balance_process((support_foot_t)motion_state.support, &in, out);
    }
    head_reflex_set_attitude(attitude_state.roll, attitude_state.pitch, attitude_state.rate[0],
                             attitude_state.rate[1]);
    head_reflex_process(motion_in.accel_g, motion_state.cycles, out);
    motion_io_write();
}
