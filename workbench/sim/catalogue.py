"""The built-in scenarios (``workbench sim list``) and ``load``, which finds one by name or path.

Each built-in is a timeline with its expectation, written down with the measurements that
chose its forces and times; the scenario tests and the benchmarks in ``bench/`` run them. The
constants the benchmarks vary (the fall matrix's forces, the side pushes) are public here.
"""

from __future__ import annotations

from pathlib import Path

from .spec import Action, Scenario, ScenarioError, read_file

FALL_MATRIX_FORCES_N = (20.0, 40.0, 80.0)
FALL_MATRIX_PART_S = 4.0  # a push, its fall and a reset to standing: one part per fall
PUSH_WALKING_FORCE_N = 8.5  # for 0.1 s
# A side push while walking, from the robot's right, for 0.1 s, at an instant of the gait
# where it topples the robot without balance. Measured at that instant on seeds 0-4
# (impulses 0.3-2.0 N s in 0.1 steps): without balance it falls from 0.5 N s up, with
# balance it walks on up to 1.5 N s, so 0.8 N s has a margin either way. At other instants
# of the gait both fall, or neither does (bench/push_recovery.py counts them).
PUSH_SIDE_WALKING_FORCE_N = 8.0
PUSH_SIDE_WALKING_AT_S = 3.25
# A hand leaning on the standing robot's side: from its right, building up over 2 s and held
# for 2 s more (22.5 N s in all). A short shove of the standing robot is caught by the feet
# alone about as well as physics allows (see the README), so this is the side push balance
# is for while standing: the lean (lean.h) moves the body over the feet against it.
# Measured (bench/lean_threshold.py, seeds 0-1, both sides): without balance it stands up to
# 5.7 N, with balance up to 8.0-9.7 N; at 7.5 N, seeds 0-4 from both sides stood (tilt < 4
# degrees) with balance and fell without.
PUSH_SIDE_STANDING_FORCE_N = 7.5
PUSH_SIDE_STANDING_RISE_S = 2.0
PUSH_SIDE_STANDING_DURATION_S = 4.0


def push(at: float, force_n: float, direction_deg: float, duration_s: float,
         rise_s: float = 0.0) -> Action:
    """A push action (``rise_s`` only when the force builds up)."""
    value = {"force_n": force_n, "direction_deg": direction_deg, "duration_s": duration_s}
    if rise_s:
        value["rise_s"] = rise_s
    return Action(at, "push", value)


def walk(at: float, vx: float = 0.0, vy: float = 0.0, vyaw: float = 0.0) -> Action:
    """A walk command action (m/s, m/s, rad/s)."""
    return Action(at, "walk", {"vx": vx, "vy": vy, "vyaw": vyaw})


def _fall_matrix() -> tuple[Action, ...]:
    """Pushes to the front, left, back and right at three strengths (4, 8 and 16 N s, every
    one enough to topple the robot), each followed by a reset to standing. 2 s after the reset
    the next push comes: time for the head reflex to release and the attitude filter to settle,
    so that every fall is judged on its own trigger. Each fall is a part of its own
    (``FALL_MATRIX_PART_S``), so ``parts.run_parts`` can run the twelve on fresh robots in
    parallel."""
    actions: list[Action] = []
    at = 0.5
    for direction in (0.0, 90.0, 180.0, 270.0):
        for force in FALL_MATRIX_FORCES_N:
            actions += [push(at, force, direction, 0.2), Action(at + 2.0, "reset", True)]
            at += FALL_MATRIX_PART_S
    return tuple(actions)


# The walk-zigzag timeline: forward-left and forward-right in turn, a change every 2 s.
_ZIGZAG = tuple(walk(0.5 + 2.0 * i, 0.12, 0.06 if i % 2 else -0.06) for i in range(10))

# reflex-false-alarms: a minute of everything but falling.
_BUSY_MINUTE = (
    walk(0.5, 0.15), walk(12.0, 0.05, 0.0, 0.4), walk(20.0, 0.0, 0.08),
    walk(26.0, -0.08), Action(31.0, "stop", True), Action(34.0, "special", "kick_left"),
    Action(38.0, "special", "kick_right"), walk(42.0, 0.0, 0.0, -0.5),
    walk(49.0, 0.12, -0.05), Action(56.0, "stop", True),
)

BUILTIN = {
    "stand": Scenario(
        "stand", 10.0, (),
        "10 s holding the standing pose, nobody touching it: must not fall",
        {"fell": False},
    ),
    "topple": Scenario(
        "topple", 5.0,
        (Action(1.0, "push", {"force_n": 40.0, "direction_deg": 0.0, "duration_s": 0.2}),),
        # The standing pose takes about 2 N s (10 N for 0.2 s) before it goes over.
        "an 8 N s push forward at 1 s, four times what the standing pose takes: must fall",
        {"fell": True},
    ),
    "walk-forward": Scenario(
        "walk-forward", 20.0, (walk(0.5, 0.15),),
        "walk forward at 0.15 m/s: at least 2 m in 20 s without falling",
        {"fell": False, "distance_m": {"min": 2.0}, "overruns": 0},
    ),
    "walk-sideways": Scenario(
        "walk-sideways", 20.0, (walk(0.5, 0.0, 0.1),),
        "walk to the left at 0.1 m/s: at least 1 m in 20 s, facing forward, without falling",
        {"fell": False, "distance_m": {"min": 1.0}, "heading_change_deg": {"min": -30.0,
                                                                           "max": 30.0},
         "overruns": 0},
    ),
    "turn": Scenario(
        "turn", 11.0, (walk(0.5, 0.0, 0.0, 0.5), Action(8.2, "stop", True)),
        "turn in place at 0.5 rad/s, stop after 180 degrees: 160-200 degrees turned, the "
        "torso within 0.15 m of where it started, no fall",
        {"fell": False, "turned_deg": {"min": 160.0, "max": 200.0},
         "distance_m": {"max": 0.15}, "overruns": 0},
    ),
    "walk-zigzag": Scenario(
        "walk-zigzag", 20.0, _ZIGZAG,
        "walk forward, the direction swinging 27 degrees left and right every 2 s: no fall, "
        "and no jerks: the walk's joint targets below 500 rad/s^2 (a step of 0.05 rad in one "
        "cycle), the servo targets with balance below 3000 rad/s^2",
        {"fell": False, "max_motion_accel": {"max": 500.0}, "max_joint_accel": {"max": 3000.0},
         "overruns": 0},
    ),
    "push-walking": Scenario(
        "push-walking", 7.0,
        (walk(0.5, 0.15), push(4.0, PUSH_WALKING_FORCE_N, 180.0, 0.1)),
        "walking forward at 0.15 m/s, a 0.85 N s push from the front at 4 s: with balance on the "
        "robot must walk on (with balance.enable = 0 the same push topples it)",
        {"fell": False, "overruns": 0},
    ),
    "push-side-walking": Scenario(
        "push-side-walking", 7.0,
        (walk(0.5, 0.15), push(PUSH_SIDE_WALKING_AT_S, PUSH_SIDE_WALKING_FORCE_N, 90.0, 0.1)),
        "walking forward at 0.15 m/s, a 0.8 N s push from the right side at 3.25 s: with "
        "balance on the robot must walk on (with balance.enable = 0 the same push topples it)",
        {"fell": False, "overruns": 0},
    ),
    "push-side-standing": Scenario(
        "push-side-standing", 10.0,
        (push(3.0, PUSH_SIDE_STANDING_FORCE_N, 90.0, PUSH_SIDE_STANDING_DURATION_S,
              PUSH_SIDE_STANDING_RISE_S),),
        "standing, a push from the right side at 3 s that builds up to 7.5 N over 2 s and holds "
        "for 2 s more (22.5 N s): with balance on the robot leans into it and stands (with "
        "balance.enable = 0 the same push topples it)",
        {"fell": False, "overruns": 0},
    ),
    "fall-matrix": Scenario(
        "fall-matrix", FALL_MATRIX_PART_S * 12, _fall_matrix(),
        "pushes to front, left, back and right at 4, 8 and 16 N s, each toppling the robot: the "
        "head reflex must fire before the impact in every fall",
        {"reflex_before_impact": True, "reflex_triggers": 12, "overruns": 0},
        part_s=FALL_MATRIX_PART_S,
    ),
    "kick-left": Scenario(
        "kick-left", 5.0, (Action(0.5, "special", "kick_left"),),
        "kick with the left foot from standing: no fall, standing upright at the end",
        {"fell": False, "upright_s": {"min": 2.0}, "overruns": 0},
    ),
    "kick-right": Scenario(
        "kick-right", 5.0, (Action(0.5, "special", "kick_right"),),
        "kick with the right foot from standing: no fall, standing upright at the end",
        {"fell": False, "upright_s": {"min": 2.0}, "overruns": 0},
    ),
    "crouch": Scenario(
        "crouch", 5.0, (Action(0.5, "special", "crouch"), Action(3.0, "stop", True)),
        "crouch, then stand again: no fall",
        {"fell": False, "upright_s": {"min": 4.0}, "overruns": 0},
    ),
    # Lying counts as fallen, so "fell" is left out: getting up shows in upright_s instead.
    "standup-front": Scenario(
        "standup-front", 13.0,
        (Action(0.5, "lay", "front"), Action(1.5, "special", "standup_front"),
         Action(7.0, "stop", True)),
        "lying on the front, settle 1 s, stand up (standup_front), then stand: upright for "
        "the last 5 s",
        {"upright_s": {"min": 5.0}, "overruns": 0},
    ),
    "standup-back": Scenario(
        "standup-back", 15.0,
        (Action(0.5, "lay", "back"), Action(1.5, "special", "standup_back"),
         Action(9.0, "stop", True)),
        "lying on the back, settle 1 s, stand up (standup_back), then stand: upright for "
        "the last 5 s",
        {"upright_s": {"min": 5.0}, "overruns": 0},
    ),
    "reflex-false-alarms": Scenario(
        "reflex-false-alarms", 60.0, _BUSY_MINUTE,
        "a minute of walking forward, turning, sideways, backward and kicking with both feet: "
        "the head reflex must never fire, and the robot never fall",
        {"fell": False, "reflex_triggers": 0, "overruns": 0},
    ),
}


def load(spec: str) -> Scenario:
    """A built-in scenario by name, or a TOML scenario file by path."""
    if spec in BUILTIN:
        return BUILTIN[spec]
    path = Path(spec)
    if not path.is_file():
        raise ScenarioError(
            f"no built-in scenario {spec!r} (built-ins: {', '.join(BUILTIN)}) and no such file"
        )
    return read_file(path)
