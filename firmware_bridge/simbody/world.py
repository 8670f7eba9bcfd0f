"""The simulated robot's body: MuJoCo physics, emulated servo buses, IMU, disturbances, truth.

:class:`World` owns one MuJoCo model and data, the two :class:`~.dynamixel.DynamixelBus`
objects whose servos drive the position actuators, and the :class:`~.sensors.ImuAdc`. It steps
physics in fixed steps (2 ms by default), applies pushes, resets to standing, lays the robot
on its front or back, and reports ground truth straight from the simulator (never through
firmware memory): torso pose and tilt, height, foot contacts, the fallen flag and the first
ground impact of head or torso. Servo commands take effect through the control table only:
goal position ramps at the servo's moving speed (or its no-load speed), torque limit and
torque enable set the actuator's force range. Given the same seed and the same calls, every
trajectory is bit-for-bit the same (MuJoCo is deterministic on one machine, the noise comes
from seeded generators).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from . import dynamixel as dxl
from .joints import JOINTS, UNIT_RAD, pose_vector, standing_pose
from .model import FOOT_GEOMS, IMPACT_GEOMS, SERVO_SPECS, BodyDimensions, humanoid_xml
from .records import GroundTruth, Push
from .sensors import ImuAdc, ImuAdcSpec

#: Moving-speed unit of the RX series: 0.111 rpm.
SPEED_UNIT_RAD_S = 0.111 * 2.0 * math.pi / 60.0
#: Torso tilt beyond which the robot counts as fallen even before it touches the ground.
FALLEN_TILT_DEG = 60.0


class World:
    """The simulated humanoid body with its servo buses and inertial sensors."""

    def __init__(self, seed: int = 0, *, dims: BodyDimensions | None = None,
                 imu_spec: ImuAdcSpec | None = None, return_delay: int = 250,
                 status_return_level: int = 1, knee_bend_deg: float = 30.0) -> None:
        self.seed = seed
        self.model = mujoco.MjModel.from_xml_string(humanoid_xml(dims))
        self.data = mujoco.MjData(self.model)
        self.timestep = float(self.model.opt.timestep)
        self.knee_bend_deg = knee_bend_deg
        m = self.model
        self._qpos_adr = np.array([m.jnt_qposadr[m.joint(j.name).id] for j in JOINTS])
        self._dof_adr = np.array([m.jnt_dofadr[m.joint(j.name).id] for j in JOINTS])
        self._actuator = np.array([m.actuator(j.name).id for j in JOINTS])
        self._torso = m.body("torso").id
        self._pelvis = m.body("pelvis").id
        self._floor = m.geom("floor").id
        self._foot_geoms = np.array([m.geom(g).id for g in FOOT_GEOMS])
        self._impact_geoms = np.array([m.geom(g).id for g in IMPACT_GEOMS])
        if (list(self._actuator) != list(range(len(JOINTS)))
                or m.sensor_adr[m.sensor("imu_gyro").id] != 0
                or m.sensor_adr[m.sensor("imu_accel").id] != 3):
            raise RuntimeError("model layout changed: actuators or IMU sensors out of order")
        # A geom can only touch the floor when its centre is within its bounding radius.
        self._impact_reach = m.geom_rbound[self._impact_geoms] + 0.01
        self._impact_watch = list(zip(self._impact_geoms.tolist(), self._impact_reach.tolist(),
                                      strict=True))
        self._fallen_cos = math.cos(math.radians(FALLEN_TILT_DEG))

        self._max_torque = np.array([SERVO_SPECS[j.servo_model]["torque"] for j in JOINTS])
        self._max_speed = np.array([SERVO_SPECS[j.servo_model]["speed"] for j in JOINTS])
        n = len(JOINTS)
        self._goal = np.zeros(n)
        self._setpoint = np.zeros(n)
        self._played: np.ndarray | None = None  # the actuators' targets behind a backlash
        self._half_play = 0.0
        self._speed_limit = self._max_speed.copy()
        self._speed_step = self._speed_limit * self.timestep
        self._neg_speed_step = -self._speed_step
        self._delta = np.zeros(n)
        self._force_limit = np.zeros(n)
        self._index_of_servo: dict[int, int] = {}
        # Torque enable, moving speed, torque limit and max torque as last applied, per servo.
        self._drive_state: list[bytes | None] = [None] * n
        self._directions = np.array([float(j.direction) for j in JOINTS])
        # units = 512 + offset + direction * angle / UNIT_RAD, as Joint.rad_to_units
        self._unit_zero = np.array([512.0 + j.offset_units for j in JOINTS])
        self._unit_gain = self._directions / UNIT_RAD
        self._goal_units = [(512 + j.offset_units, j.direction * UNIT_RAD) for j in JOINTS]
        # v / (d * S) == (d * v) / S exactly, d being +-1; the same for the load.
        self._signed_gain = np.array([self._directions * SPEED_UNIT_RAD_S,
                                      self._directions * self._max_torque])
        self._present_float = np.zeros((3, n))
        self._present = np.zeros((n, 3), dtype="<u2")
        self._present_generation = -1
        #: Counts the changes of the body's state (physics steps, placements): what was sampled
        #: from it at one generation holds until the next.
        self.generation = 0
        # Views into MuJoCo's buffers, which stay put for the life of the data.
        d = self.data
        self._ctrl = d.ctrl
        self._qpos, self._qvel, self._actuator_force = d.qpos, d.qvel, d.actuator_force
        self._xfrc_torso = d.xfrc_applied[self._torso, :3]
        self._xmat = d.xmat
        self._geom_z = d.geom_xpos[:, 2]
        self._imu_truth = d.sensordata[:6]

        self.buses = [dxl.DynamixelBus([]), dxl.DynamixelBus([])]
        for index, j in enumerate(JOINTS):
            servo = dxl.ServoEmulator(j.servo_id, j.servo_model, return_delay=return_delay,
                                      status_return_level=status_return_level)
            servo.on_command = self._servo_commanded
            servo.sample_state = self._servo_state
            self._index_of_servo[id(servo)] = index
            self.buses[j.bus].servos.append(servo)
        self.servos = [self.buses[j.bus].servo(j.servo_id) for j in JOINTS]

        self.imu = ImuAdc(seed, imu_spec)
        self._push: Push | None = None
        self._step_ends: list[float] = []
        self._step_truth: list[np.ndarray] = []
        self._fall_time: float | None = None
        self._impact_time: float | None = None
        self.reset_standing()

    # -- servo <-> actuator ---------------------------------------------------------------

    def _servo_commanded(self, servo: dxl.ServoEmulator) -> None:
        i = self._index_of_servo[id(servo)]
        if servo.goal_only and self._drive_state[i] is not None:
            # Only the goal moved (every cycle's SYNC_WRITE): the rest needs no recomputing.
            # Joint.units_to_rad, d * (units - zero) * unit == (units - zero) * (d * unit).
            t = servo.table
            zero, gain = self._goal_units[i]
            self._goal[i] = ((t[dxl.GOAL_POSITION] | t[dxl.GOAL_POSITION + 1] << 8) - zero) * gain
            return
        j = JOINTS[i]
        table = servo.table
        drive = bytes(table[dxl.TORQUE_ENABLE:dxl.TORQUE_ENABLE + 1]) + bytes(
            table[dxl.MOVING_SPEED:dxl.TORQUE_LIMIT + 2]) + bytes(
            table[dxl.MAX_TORQUE:dxl.MAX_TORQUE + 2])
        if drive == self._drive_state[i]:
            self._goal[i] = j.units_to_rad(servo.goal_position)
            return
        self._drive_state[i] = drive
        was_enabled = self._force_limit[i] > 0.0
        self._goal[i] = j.units_to_rad(servo.goal_position)
        speed = servo.moving_speed
        self._speed_limit[i] = (self._max_speed[i] if speed == 0
                                else min(self._max_speed[i], speed * SPEED_UNIT_RAD_S))
        self._speed_step[i] = self._speed_limit[i] * self.timestep
        self._neg_speed_step[i] = -self._speed_step[i]
        limit = min(servo.torque_limit, servo.get16(dxl.MAX_TORQUE)) / 1023.0
        self._force_limit[i] = self._max_torque[i] * limit if servo.torque_enabled else 0.0
        self.model.actuator_forcerange[self._actuator[i]] = (-self._force_limit[i],
                                                             self._force_limit[i])
        if servo.torque_enabled and not was_enabled:
            # Switching torque on, the servo moves from where it is, not from an old setpoint.
            self._setpoint[i] = self.data.qpos[self._qpos_adr[i]]

    def _servo_state(self, servo: dxl.ServoEmulator) -> dxl.PresentState:
        """Present position, speed and load of one servo (see :meth:`present_raw`)."""
        position, speed, load = self.present_raw()[self._index_of_servo[id(servo)]].tolist()
        return dxl.PresentState(position, speed, load)

    def samples(self, servo: dxl.ServoEmulator) -> bool:
        """True if the servo is this world's and its present values are sampled from it."""
        return id(servo) in self._index_of_servo and servo.sample_state == self._servo_state

    def index_of(self, servo: dxl.ServoEmulator) -> int:
        """The servo's place in :data:`.joints.JOINTS` (and in :meth:`present_raw`)."""
        return self._index_of_servo[id(servo)]

    def present_raw(self) -> np.ndarray:
        """Present position, speed and load of every servo in RX units, an ``(n, 3)`` uint16
        view in JOINTS order (speed and load: magnitude in bits 0-9, bit 10 set when negative).

        Sampled once per physics step, for all servos at once: a status query in between
        sees the state of the last step, as the servo's own sampling would. Read only; the
        next step overwrites it."""
        if self._present_generation != self.generation:
            self._sample_present()
        return self._present

    def present_sources(self) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray,
                                       np.ndarray]:
        """How :meth:`present_raw` samples, for someone who samples the same way elsewhere:
        the arrays (MuJoCo's qpos, qvel and actuator forces, which stay put), per servo the
        indices into them ``(n, 3)`` and the coefficients ``(n, 4)``: position units = c1 *
        qpos + c0, speed = qvel / c2, load = force / c3 * 1023 (then rounded and encoded)."""
        index = np.stack([self._qpos_adr, self._dof_adr, np.arange(len(JOINTS))], axis=1)
        coefficients = np.stack([self._unit_zero, self._unit_gain, *self._signed_gain], axis=1)
        return (self._qpos, self._qvel, self._actuator_force), index, coefficients

    def _sample_present(self) -> None:
        # Rows: position units, speed, load. The same operations in the same order as one
        # servo at a time (units = zero + gain * angle, speed = direction * qvel / unit, load
        # = direction * force / max torque * 1023), so bit for bit the same numbers.
        x = self._present_float
        np.take(self._qpos, self._qpos_adr, out=x[0])
        np.take(self._qvel, self._dof_adr, out=x[1])
        x[2] = self._actuator_force
        x[0] *= self._unit_gain
        x[0] += self._unit_zero
        signed = x[1:]
        np.divide(signed, self._signed_gain, out=signed)
        x[2] *= 1023.0
        # Bit 10 marks a negative value whose magnitude rounds to at least 1, i.e. one below
        # -0.5 (rint rounds half to even: 0.5 gives 0).
        negative = signed < -0.5
        np.abs(signed, out=signed)
        np.rint(x, out=x)
        np.minimum(x, 1023.0, out=x)
        np.maximum(x, 0.0, out=x)  # positions below 0; the magnitudes are not negative
        np.add(signed, 1024.0, out=signed, where=negative)
        self._present.T[:] = x
        self._present_generation = self.generation

    def servo_for(self, joint_name: str) -> dxl.ServoEmulator:
        for j, servo in zip(JOINTS, self.servos, strict=True):
            if j.name == joint_name:
                return servo
        raise KeyError(f"no joint named {joint_name!r}")

    def command_pose(self, pose: dict[str, float], torque_on: bool = True) -> None:
        """Write goal positions into the servos' tables directly, as a hand on the robot
        would, bypassing the bus (the firmware path goes through the buses' bytes)."""
        vector = pose_vector(pose)
        for j, servo, angle in zip(JOINTS, self.servos, vector, strict=True):
            units = j.rad_to_units(float(angle))
            servo.write_params(bytes([dxl.GOAL_POSITION, units & 0xFF, units >> 8]))
            servo.write_params(bytes([dxl.TORQUE_ENABLE, int(torque_on)]))

    # -- placing the body ----------------------------------------------------------------

    def reset_standing(self) -> None:
        """Stand the robot up in its standing pose, servos holding it; the clock runs on."""
        self._place(standing_pose(self.knee_bend_deg), orientation=(1.0, 0.0, 0.0, 0.0))

    def lay(self, on: str) -> None:
        """Put the robot lying on its ``"front"`` or ``"back"``, servos holding the pose."""
        if on not in ("front", "back"):
            raise ValueError(f"lay on 'front' or 'back', not {on!r}")
        angle = math.pi / 2 if on == "front" else -math.pi / 2
        self._place(standing_pose(self.knee_bend_deg),
                    orientation=(math.cos(angle / 2), 0.0, math.sin(angle / 2), 0.0))

    def _place(self, pose: dict[str, float], orientation: tuple[float, float, float, float]
               ) -> None:
        now = float(self.data.time)
        mujoco.mj_resetData(self.model, self.data)
        self.data.time = now
        self.data.qpos[3:7] = orientation
        self.data.qpos[self._qpos_adr] = pose_vector(pose)
        mujoco.mj_kinematics(self.model, self.data)
        # Lowest point on the floor, with a hair of clearance so the start is contact-free.
        self.data.qpos[2] -= self._lowest_point() - 1e-4
        self.command_pose(pose)
        self._setpoint[:] = self._goal
        self.data.ctrl[:] = self._setpoint
        if self._played is not None:
            self._played[:] = self._setpoint
        mujoco.mj_forward(self.model, self.data)
        self._push = None
        self.generation += 1
        self.data.xfrc_applied[:] = 0.0
        self._fall_time = None
        self._impact_time = None
        self._step_ends.clear()
        self._step_truth.clear()
        self.imu.restart(now + self.imu.period_s)

    def _lowest_point(self) -> float:
        m, d = self.model, self.data
        lowest = math.inf
        for g in range(m.ngeom):
            if g == self._floor:
                continue
            pos = d.geom_xpos[g]
            rot = d.geom_xmat[g].reshape(3, 3)
            size = m.geom_size[g]
            kind = m.geom_type[g]
            if kind == mujoco.mjtGeom.mjGEOM_BOX:
                # The lowest corner: each half-extent along the axis that points down most.
                z = pos[2] - float(np.abs(rot[2, :]) @ size)
            elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
                z = pos[2] - abs(rot[2, 2]) * size[1] - size[0]
            else:
                z = pos[2] - size[0]
            lowest = min(lowest, z)
        return lowest

    def set_backlash(self, play_rad: float) -> None:
        """Give every servo a gear backlash of ``play_rad`` (total play; 0: none, the default):
        the actuator's target follows the servo's setpoint only once the slack is taken up."""
        if not (math.isfinite(play_rad) and play_rad >= 0.0):
            raise ValueError(f"backlash must be a finite non-negative angle, not {play_rad}")
        self._half_play = play_rad / 2.0
        self._played = self._setpoint.copy() if play_rad > 0.0 else None

    # -- disturbances --------------------------------------------------------------------

    def push(self, force_n: float, direction_deg: float = 0.0, duration_s: float = 0.1,
             elevation_deg: float = 0.0, rise_s: float = 0.0) -> None:
        """Push the torso from now on for ``duration_s``: ``direction_deg`` 0 is the world's
        +x (the robot's front after a reset), 90 is +y (its left); ``elevation_deg`` tilts the
        force up from the horizontal. An impulse is a short push: ``J = force * duration``.
        With ``rise_s`` the force grows linearly from zero over that time and then holds, as
        a hand that leans on the robot (the impulse is then ``force * (duration - rise/2)``)."""
        if not (math.isfinite(force_n) and force_n >= 0.0):
            raise ValueError(f"push force must be a finite non-negative number, not {force_n}")
        if not (math.isfinite(duration_s) and duration_s > 0.0):
            raise ValueError(f"push duration must be positive, not {duration_s}")
        if not (math.isfinite(rise_s) and 0.0 <= rise_s <= duration_s):
            raise ValueError(f"push rise time must be between 0 and the duration, not {rise_s}")
        a, e = math.radians(direction_deg), math.radians(elevation_deg)
        force = force_n * np.array([math.cos(a) * math.cos(e), math.sin(a) * math.cos(e),
                                    math.sin(e)])
        start = float(self.data.time)
        self._push = Push(force, start, start + duration_s, rise_s)
        self.data.xfrc_applied[self._torso, :3] = 0.0

    @property
    def active_push(self) -> Push | None:
        """The push under way or about to start, if any."""
        return self._push

    # -- time ----------------------------------------------------------------------------

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def step(self) -> None:
        """One physics step."""
        d = self.data
        delta = self._delta
        # np.clip(goal - setpoint, -step, step), as its two halves (no wrapper per call).
        np.subtract(self._goal, self._setpoint, out=delta)
        np.maximum(delta, self._neg_speed_step, out=delta)
        np.minimum(delta, self._speed_step, out=delta)
        self._setpoint += delta
        if self._played is None:
            self._ctrl[:] = self._setpoint  # actuators in JOINTS order (checked at construction)
        else:  # the play operator: the output moves once the gear's slack is taken up
            np.clip(self._played, self._setpoint - self._half_play,
                    self._setpoint + self._half_play, out=self._played)
            self._ctrl[:] = self._played
        if self._push is not None:
            now = d.time
            if self._push.start_s <= now < self._push.end_s - 1e-9:
                self._xfrc_torso[:] = self._push.force_at(now)
            else:
                self._xfrc_torso[:] = 0.0
                if now >= self._push.end_s - 1e-9:
                    self._push = None
        mujoco.mj_step(self.model, d)
        self.generation += 1
        if self._impact_time is None:
            self._watch_contacts()
        now = d.time
        if self._fall_time is None and self._xmat[self._torso, 8] < self._fallen_cos:
            self._fall_time = now
        self._step_ends.append(now)
        self._step_truth.append(self._imu_truth.copy())
        if len(self._step_ends) > 1000:
            # Nobody is taking samples: keep the last two seconds, not everything.
            del self._step_ends[:500], self._step_truth[:500]

    def advance(self, seconds: float) -> None:
        """Step physics for ``seconds`` (rounded to whole steps)."""
        for _ in range(max(0, round(seconds / self.timestep))):
            self.step()

    def take_adc_samples(self, out: np.ndarray | None = None) -> np.ndarray:
        """ADC samples (n, 6) taken since the last call, in :data:`.sensors.CHANNELS` order
        (written into ``out`` if given, see :meth:`.sensors.ImuAdc.sample_steps`)."""
        if not self._step_ends:
            return np.empty((0, 6), dtype=np.uint16)
        if len(self._step_ends) == 1:
            ends, truth = self._step_ends, self._step_truth[0][None, :]
        else:
            ends, truth = self._step_ends, np.array(self._step_truth)
        samples = self.imu.sample_steps(ends, truth, out)
        self._step_ends.clear()
        self._step_truth.clear()
        return samples

    def take_adc_noise(self) -> tuple[int, np.ndarray, int, np.ndarray, int] | None:
        """For a sampler elsewhere, right after one physics step: the noise of its ADC samples
        (:meth:`.sensors.ImuAdc.noise_step`; truth :attr:`imu_truth`), or ``None`` if more
        steps are pending (then :meth:`take_adc_samples`)."""
        if len(self._step_ends) != 1:
            return None
        end = self._step_ends[0]
        self._step_ends.clear()
        self._step_truth.clear()
        return self.imu.noise_step(end)

    @property
    def imu_truth(self) -> np.ndarray:
        """The last step's true gyro and accelerometer values: a view of MuJoCo's (fixed)."""
        return self._imu_truth

    def _watch_contacts(self) -> None:
        d = self.data
        # Reading MuJoCo's contact list costs more than a physics step; only look when a
        # torso, pelvis or head geom is low enough that it could touch the floor.
        if d.ncon == 0:
            return
        z = self._geom_z
        if all(z[g] > reach for g, reach in self._impact_watch):
            return
        pairs = d.contact.geom[:d.ncon]
        hit = np.isin(pairs, self._impact_geoms).any(axis=1) & (pairs == self._floor).any(axis=1)
        if hit.any():
            self._impact_time = float(d.time)
            if self._fall_time is None:
                self._fall_time = self._impact_time

    # -- ground truth ----------------------------------------------------------------------

    @property
    def tilt_deg(self) -> float:
        """Torso tilt from the vertical, cheaply (no contact scan): for per-cycle metrics."""
        return self._tilt_deg()

    @property
    def heading_deg(self) -> float:
        """Which way the robot faces in the horizontal plane, 0 = world +x, 90 = +y.

        From the torso's forward (x) axis; once that points mostly up or down (the robot lies
        on its front or back) from its up axis, which then points forward (lying on the front)
        or backward (on the back), so a fall does not flip the heading as Euler yaw would.
        """
        rot = self.data.xmat[self._torso].reshape(3, 3)
        forward = rot[:, 0]
        if math.hypot(forward[0], forward[1]) < 0.3:
            forward = rot[:, 2] * (1.0 if forward[2] < 0 else -1.0)
        return math.degrees(math.atan2(forward[1], forward[0]))

    @property
    def fall_time_s(self) -> float | None:
        return self._fall_time

    @property
    def impact_time_s(self) -> float | None:
        return self._impact_time

    def _tilt_deg(self) -> float:
        up = float(self.data.xmat[self._torso][8])  # R[2, 2]: torso z axis . world z
        return math.degrees(math.acos(max(-1.0, min(1.0, up))))

    def _foot_contacts(self) -> tuple[bool, bool]:
        d = self.data
        pairs = d.contact.geom[:d.ncon]
        on_floor = (pairs == self._floor).any(axis=1)
        return tuple(bool(((pairs == g).any(axis=1) & on_floor).any())  # type: ignore[return-value]
                     for g in self._foot_geoms)

    def ground_truth(self) -> GroundTruth:
        d = self.data
        rot = d.xmat[self._torso].reshape(3, 3)
        # Z-Y-X (yaw, pitch, roll) angles of the torso frame.
        pitch = math.degrees(math.asin(max(-1.0, min(1.0, -rot[2, 0]))))
        roll = math.degrees(math.atan2(rot[2, 1], rot[2, 2]))
        yaw = math.degrees(math.atan2(rot[1, 0], rot[0, 0]))
        tilt = self._tilt_deg()
        left, right = self._foot_contacts()
        return GroundTruth(
            time_s=float(d.time),
            torso_position=tuple(float(v) for v in d.xpos[self._torso]),  # type: ignore[arg-type]
            torso_quaternion=tuple(float(v) for v in d.xquat[self._torso]),  # type: ignore[arg-type]
            roll_deg=roll,
            pitch_deg=pitch,
            yaw_deg=yaw,
            tilt_deg=tilt,
            height_m=float(d.xpos[self._pelvis][2]),
            left_foot_contact=left,
            right_foot_contact=right,
            fallen=self._impact_time is not None or tilt > FALLEN_TILT_DEG,
            fall_time_s=self._fall_time,
            impact_time_s=self._impact_time,
        )

    def joint_angles(self) -> np.ndarray:
        """Joint angles (rad) in :data:`.joints.JOINTS` order."""
        return self.data.qpos[self._qpos_adr].copy()

    def state_vector(self) -> np.ndarray:
        """Everything that determines the future: time, positions, velocities, setpoints."""
        d = self.data
        return np.concatenate([[d.time], d.qpos, d.qvel, self._setpoint])


__all__ = ["FALLEN_TILT_DEG", "GroundTruth", "Push", "World"]
