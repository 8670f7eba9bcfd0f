"""MJCF of the kid-size humanoid, generated from one set of dimensions and the joint table.

The model is written by code rather than kept as a static ``.xml`` because the legs must have
equal thigh and shank lengths (the leg IK relies on it), left and right are mirror images, and
the joint names, axes and ranges must match the servo table in :mod:`.joints`: generating it
makes all three true by construction instead of by care. ``humanoid_xml()`` returns the text
(``python -m firmware_bridge.simbody.model`` prints it, for viewing in MuJoCo's ``simulate``).

The body is shaped like the Darmstadt Dribblers' DD2008: about 0.5 m tall and 3 kg, boxes,
capsules and spheres only. Servos are MuJoCo position actuators with gains and torque limits
of RX-64 (legs) and RX-28 (arms, head, waist) servos, a reflected rotor inertia (armature) and
gearbox friction. Robot parts collide with the floor but not with each other (a deliberate
simplification: self-collision would only matter for poses the motion modules avoid).
"""

from __future__ import annotations

from dataclasses import dataclass

from .joints import JOINTS, Joint, joint


@dataclass(frozen=True)
class BodyDimensions:
    """Lengths in m, masses in kg. ``leg_segment`` is both thigh and shank."""

    leg_segment: float = 0.11
    hip_width: float = 0.045  # lateral offset of each hip from the centre
    hip_drop: float = 0.035  # hip joints below the pelvis centre
    ankle_height: float = 0.032  # ankle joints above the sole
    foot_size: tuple[float, float, float] = (0.13, 0.075, 0.012)
    pelvis_size: tuple[float, float, float] = (0.08, 0.12, 0.05)
    torso_size: tuple[float, float, float] = (0.085, 0.13, 0.13)
    head_radius: float = 0.045
    upper_arm: float = 0.085
    lower_arm: float = 0.09
    pelvis_mass: float = 0.38
    torso_mass: float = 0.78  # battery and electronics
    head_mass: float = 0.20
    hip_block_mass: float = 0.10
    thigh_mass: float = 0.18
    shank_mass: float = 0.15
    ankle_block_mass: float = 0.06
    foot_mass: float = 0.12
    upper_arm_mass: float = 0.12
    lower_arm_mass: float = 0.08
    timestep: float = 0.002


# Servo data: stall torque (N m) at the robot's supply, the proportional gain a stiff
# compliance setting gives (N m / rad), the no-load speed (rad/s), rotor inertia reflected
# through the gearbox (kg m^2) and gearbox friction (N m).
SERVO_SPECS: dict[str, dict[str, float]] = {
    "RX-64": {"torque": 5.3, "kp": 32.0, "kv": 0.35, "speed": 6.0, "armature": 0.006,
              "frictionloss": 0.03},
    "RX-28": {"torque": 2.8, "kp": 14.0, "kv": 0.15, "speed": 7.0, "armature": 0.003,
              "frictionloss": 0.02},
}

FOOT_GEOMS = ("left_foot", "right_foot")
IMPACT_GEOMS = ("torso", "pelvis", "head")  # ground contact of these means a fall


def _f(*values: float) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def _joint_xml(j: Joint) -> str:
    spec = SERVO_SPECS[j.servo_model]
    lo, hi = j.range_deg
    return (
        f'<joint name="{j.name}" axis="{_f(*j.axis)}" range="{_f(lo, hi)}" '
        f'armature="{spec["armature"]}" frictionloss="{spec["frictionloss"]}" damping="0.05"/>'
    )


def _leg_xml(side: str, d: BodyDimensions) -> str:
    y = d.hip_width if side == "left" else -d.hip_width
    fx, fy, fz = d.foot_size
    seg = d.leg_segment
    # The foot's centre sits a little forward of the ankle, as on most kid-size robots.
    return f"""
    <body name="{side}_hip" pos="{_f(0, y, -d.hip_drop)}">
      {_joint_xml(joint(f"{side}_hip_yaw"))}
      <geom name="{side}_hip_block" type="box" size="{_f(0.02, 0.02, 0.015)}"
            mass="{d.hip_block_mass / 2}"/>
      <body name="{side}_hip_roll_link">
        {_joint_xml(joint(f"{side}_hip_roll"))}
        <geom name="{side}_hip_roll_block" type="sphere" size="0.012"
              mass="{d.hip_block_mass / 2}"/>
        <body name="{side}_thigh">
          {_joint_xml(joint(f"{side}_hip_pitch"))}
          <geom name="{side}_thigh" type="capsule" fromto="{_f(0, 0, -0.01, 0, 0, -seg + 0.01)}"
                size="0.022" mass="{d.thigh_mass}"/>
          <body name="{side}_shank" pos="{_f(0, 0, -seg)}">
            {_joint_xml(joint(f"{side}_knee_pitch"))}
            <geom name="{side}_shank" type="capsule" fromto="{_f(0, 0, -0.01, 0, 0, -seg + 0.01)}"
                  size="0.02" mass="{d.shank_mass}"/>
            <body name="{side}_ankle" pos="{_f(0, 0, -seg)}">
              {_joint_xml(joint(f"{side}_ankle_pitch"))}
              <geom name="{side}_ankle_block" type="sphere" size="0.012"
                    mass="{d.ankle_block_mass}"/>
              <body name="{side}_foot">
                {_joint_xml(joint(f"{side}_ankle_roll"))}
                <geom name="{side}_foot" type="box" class="foot"
                      pos="{_f(0.012, 0, -d.ankle_height + fz / 2)}"
                      size="{_f(fx / 2, fy / 2, fz / 2)}" mass="{d.foot_mass}"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>"""


def _arm_xml(side: str, d: BodyDimensions) -> str:
    _, ty, tz = d.torso_size
    y = (ty / 2 + 0.02) if side == "left" else -(ty / 2 + 0.02)
    return f"""
      <body name="{side}_shoulder" pos="{_f(0, y, tz - 0.02)}">
        {_joint_xml(joint(f"{side}_shoulder_pitch"))}
        <geom name="{side}_shoulder_block" type="sphere" size="0.015" mass="0.03"/>
        <body name="{side}_upper_arm">
          {_joint_xml(joint(f"{side}_shoulder_roll"))}
          <geom name="{side}_upper_arm" type="capsule"
                fromto="{_f(0, 0, -0.01, 0, 0, -d.upper_arm)}" size="0.018"
                mass="{d.upper_arm_mass}"/>
          <body name="{side}_lower_arm" pos="{_f(0, 0, -d.upper_arm)}">
            {_joint_xml(joint(f"{side}_elbow_pitch"))}
            <geom name="{side}_lower_arm" type="capsule"
                  fromto="{_f(0, 0, -0.01, 0, 0, -d.lower_arm)}" size="0.016"
                  mass="{d.lower_arm_mass}"/>
          </body>
        </body>
      </body>"""


def _actuators_xml() -> str:
    lines = []
    for j in JOINTS:
        spec = SERVO_SPECS[j.servo_model]
        torque = spec["torque"]
        lines.append(
            f'<position name="{j.name}" joint="{j.name}" kp="{spec["kp"]}" kv="{spec["kv"]}" '
            f'forcelimited="true" forcerange="{_f(-torque, torque)}"/>'
        )
    return "\n    ".join(lines)


def humanoid_xml(dims: BodyDimensions | None = None) -> str:
    """The complete MJCF document."""
    d = dims or BodyDimensions()
    px, py, pz = d.pelvis_size
    tx, ty, tz = d.torso_size
    # Standing height is fixed later from the feet; this only has to be above the floor.
    start_z = 2 * d.leg_segment + d.hip_drop + d.ankle_height + 0.05
    return f"""<mujoco model="kidsize_humanoid">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="{d.timestep}" integrator="implicitfast" gravity="0 0 -9.81"/>
  <default>
    <!-- Robot geoms touch the floor (contype 2 vs conaffinity 2) but not one another. -->
    <geom contype="2" conaffinity="1" friction="0.9 0.01 0.001" rgba="0.6 0.6 0.65 1"/>
    <default class="foot">
      <geom friction="1.0 0.01 0.001" rgba="0.2 0.2 0.2 1"/>
    </default>
  </default>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 0.05" contype="1" conaffinity="2"
          rgba="0.35 0.5 0.35 1"/>
    <light pos="0 0 3" dir="0 0 -1"/>
    <body name="pelvis" pos="{_f(0, 0, start_z)}">
      <freejoint name="root"/>
      <geom name="pelvis" type="box" size="{_f(px / 2, py / 2, pz / 2)}" mass="{d.pelvis_mass}"/>
      <body name="torso" pos="{_f(0, 0, pz / 2)}">
        {_joint_xml(joint("waist_yaw"))}
        <geom name="torso" type="box" pos="{_f(0, 0, tz / 2)}" size="{_f(tx / 2, ty / 2, tz / 2)}"
              mass="{d.torso_mass}"/>
        <site name="imu" pos="{_f(0, 0, tz * 0.4)}" size="0.01"/>
        <body name="neck" pos="{_f(0, 0, tz + 0.01)}">
          {_joint_xml(joint("head_pan"))}
          <geom name="neck" type="capsule" fromto="0 0 0 0 0 0.02" size="0.012" mass="0.03"/>
          <body name="head_link" pos="0 0 0.025">
            {_joint_xml(joint("head_tilt"))}
            <geom name="head" type="sphere" pos="{_f(0, 0, d.head_radius)}"
                  size="{d.head_radius}" mass="{d.head_mass}"/>
          </body>
        </body>{_arm_xml("left", d)}{_arm_xml("right", d)}
      </body>{_leg_xml("left", d)}{_leg_xml("right", d)}
    </body>
  </worldbody>
  <actuator>
    {_actuators_xml()}
  </actuator>
  <sensor>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
  </sensor>
</mujoco>
"""


if __name__ == "__main__":
    print(humanoid_xml())
