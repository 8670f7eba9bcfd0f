/*
 * robot_servos.c - the joint servos on two Dynamixel 1.0 buses, driven through the bus master.
 *
 * Each bus gets a dxl_port_t over the platform's bus hooks, the servos the joint table puts on
 * it, and autopolling of present position, speed and load: control packets (one SYNC_WRITE of
 * goal positions per bus and cycle, torque enable when it changes) go first, status queries
 * fill the rest of the cycle, as in the thesis firmware. Replies update robot_joint_present.
 * A change of a joint's ID or bus re-registers the servos (the bus counters restart then).
 */
#include "robot_servos.h"

#include "fw_main.h"
#include "param.h"
#include "robot.h"

/* Re-send the torque state this often even without a change, so a servo that browned out
 * and came back with torque off is caught within a second. */
#define TORQUE_REFRESH_CYCLES 100u

/* Holds the ports' function pointers: protected from PC writes (see FW_PROTECTED). */
dxl_bus_t robot_buses[ROBOT_BUS_COUNT] FW_PROTECTED;
robot_bus_stats_t robot_bus_stats;
uint8_t robot_torque_enabled;
uint8_t robot_present_valid[JOINT_COUNT];

static uint8_t wired_id[JOINT_COUNT];
static uint8_t wired_bus[JOINT_COUNT];
static uint8_t torque_sent_once;
static uint32_t torque_age_cycles;
static uint8_t return_level;
static uint16_t reply_timeout_us;
static uint8_t torque_at_start;
static uint8_t started;

static const param_def_t servo_params[] = {
    PARAM_U8("robot.servo_status_return_level", return_level, 0, 2, 1, PARAM_FLAG_PERSISTENT, "",
             "Status return level the servos are configured with (0 PING only, 1 READ, 2 all)"),
    PARAM_U16("robot.servo_reply_timeout_us", reply_timeout_us, 50, 5000, 600,
              PARAM_FLAG_PERSISTENT, "us",
              "Time allowed for a servo's return delay on top of its reply bytes"),
    PARAM_BOOL("robot.torque_at_start", torque_at_start, 1, PARAM_FLAG_PERSISTENT,
               "Switch servo torque on at start-up, so the robot holds its standing pose"),
};

static uint16_t port_write(void *ctx, const uint8_t *data, uint16_t len)
{
    unsigned bus = (unsigned)(uintptr_t)ctx;
    return (uint16_t)fw_devices()->bus_write(bus, data, len);
}

static uint16_t port_read(void *ctx, uint8_t *buf, uint16_t cap)
{
    unsigned bus = (unsigned)(uintptr_t)ctx;
    return (uint16_t)fw_devices()->bus_read(bus, buf, cap);
}

static bool port_tx_complete(void *ctx)
{
    unsigned bus = (unsigned)(uintptr_t)ctx;
    return fw_devices()->bus_busy(bus) == 0;
}

static uint32_t port_now_us(void *ctx)
{
    (void)ctx;
    return fw_platform()->time_us();
}

static void wire_buses(void)
{
    unsigned b, j;
    dxl_config_t config = dxl_default_config();
    config.status_return_level = return_level;
    config.reply_timeout_us = reply_timeout_us;
    for (b = 0; b < ROBOT_BUS_COUNT; b++) {
        dxl_port_t port;
        port.ctx = (void *)(uintptr_t)b;
        port.write = port_write;
        port.read = port_read;
        port.tx_complete = port_tx_complete;
        port.now_us = port_now_us;
        dxl_bus_init(&robot_buses[b], &port, &config);
        /* Position, speed and load in one READ: 6 bytes, a 12-byte reply. */
        dxl_bus_set_autopoll(&robot_buses[b], DXL_ADDR_PRESENT_POSITION, 6u);
    }
    for (j = 0; j < JOINT_COUNT; j++) {
        wired_id[j] = robot_joints[j].servo_id;
        wired_bus[j] = robot_joints[j].bus;
        robot_present_valid[j] = 0;
        if (wired_bus[j] < ROBOT_BUS_COUNT) {
            (void)dxl_bus_add_servo(&robot_buses[wired_bus[j]], wired_id[j]);
        }
    }
    torque_sent_once = 0;
}

static int wiring_changed(void)
{
    unsigned j;
    for (j = 0; j < JOINT_COUNT; j++) {
        if (wired_id[j] != robot_joints[j].servo_id || wired_bus[j] != robot_joints[j].bus) {
            return 1;
        }
    }
    return robot_buses[0].config.status_return_level != return_level ||
           robot_buses[0].config.reply_timeout_us != reply_timeout_us;
}

void robot_servos_register_params(void)
{
    (void)PARAM_REGISTER_TABLE(servo_params);
}

void robot_servos_init(void)
{
    robot_bus_stats_t zero = {0};
    unsigned j;
    robot_bus_stats = zero;
    robot_torque_enabled = 0;
    torque_age_cycles = 0;
    started = 0;
    for (j = 0; j < JOINT_COUNT; j++) {
        robot_present_valid[j] = 0;
    }
    if (fw_platform() != NULL && fw_devices() != NULL) {
        wire_buses();
    }
}

void robot_servos_poll(void)
{
    unsigned b;
    if (fw_platform() == NULL || fw_devices() == NULL) {
        return;
    }
    for (b = 0; b < ROBOT_BUS_COUNT; b++) {
        dxl_poll(&robot_buses[b]);
    }
}

void robot_servos_cycle_begin(void)
{
    unsigned b, j;
    robot_bus_stats_t s = {0};
    if (fw_platform() == NULL || fw_devices() == NULL) {
        return;
    }
    fw_platform()->irq_lock();
    for (b = 0; b < ROBOT_BUS_COUNT; b++) {
        dxl_cycle_begin(&robot_buses[b]);
        s.status_queries += robot_buses[b].last_cycle.queries_answered;
        s.timeouts += robot_buses[b].last_cycle.timeouts;
        s.control_packets += robot_buses[b].last_cycle.control_sent;
        s.total_timeouts += robot_buses[b].total.timeouts;
        s.total_corrupt += robot_buses[b].total.corrupt;
    }
    for (j = 0; j < JOINT_COUNT; j++) {
        const dxl_servo_t *servo;
        if (wired_bus[j] >= ROBOT_BUS_COUNT) {
            continue;
        }
        servo = dxl_bus_servo(&robot_buses[wired_bus[j]], wired_id[j]);
        if (servo != NULL && servo->seen) {
            robot_joint_present[j] = robot_units_to_rad(j, servo->present_position);
            robot_joint_load[j] = robot_load_fraction(j, servo->present_load);
            robot_present_valid[j] = 1;
        }
    }
    fw_platform()->irq_unlock();
    robot_bus_stats = s;
}

static void send_goals(unsigned bus)
{
    uint8_t ids[JOINT_COUNT];
    uint8_t data[2u * JOINT_COUNT];
    size_t count = 0;
    unsigned j;
    for (j = 0; j < JOINT_COUNT; j++) {
        if (wired_bus[j] != bus) {
            continue;
        }
        ids[count] = wired_id[j];
        dxl_put_u16(&data[2u * count],
                    robot_rad_to_units(j, (robot_manual_mask >> j) & 1u ? robot_manual_target[j]
                                                                        : robot_joint_target[j]));
        count++;
    }
    if (count > 0) {
        (void)dxl_control_sync_write(&robot_buses[bus], DXL_ADDR_GOAL_POSITION, 2u, ids, data,
                                     count);
    }
}

void robot_servos_output(void)
{
    unsigned b;
    uint8_t want;
    int send_torque;
    if (!started) {
        /* Here rather than at init: the stored parameters are loaded after init. */
        started = 1;
        /* Not over an emergency stop the PC sent before this first cycle ran. */
        if (torque_at_start && !fw_flags.estop) {
            fw_flags.torque_on = 1;
        }
    }
    want = (uint8_t)(fw_flags.torque_on && !fw_flags.estop);
    if (fw_platform() == NULL || fw_devices() == NULL) {
        robot_torque_enabled = want;
        return;
    }
    if (wiring_changed()) {
        fw_platform()->irq_lock();
        wire_buses();
        fw_platform()->irq_unlock();
    }
    torque_age_cycles++;
    send_torque = !torque_sent_once || want != robot_torque_enabled ||
                  torque_age_cycles >= TORQUE_REFRESH_CYCLES;
    fw_platform()->irq_lock();
    for (b = 0; b < ROBOT_BUS_COUNT; b++) {
        /* Goals before torque: a servo switched on moves to the new target, not an old one. */
        send_goals(b);
        if (send_torque) {
            (void)dxl_control_write(&robot_buses[b], DXL_ID_BROADCAST, DXL_ADDR_TORQUE_ENABLE,
                                    &want, 1u);
        }
    }
    fw_platform()->irq_unlock();
    if (send_torque) {
        robot_torque_enabled = want;
        torque_sent_once = 1;
        torque_age_cycles = 0;
    }
}
