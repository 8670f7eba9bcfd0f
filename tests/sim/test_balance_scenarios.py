"""Balance on the simulated body: the measured benefit of the gyro drift compensation.

A balance PID's I term sums the tilt's change since the controller started (``balance.h``):
without drift compensation the fused tilt is the integral of the bias-corrected rate, so the
I term integrates whatever bias the start-up calibration left and the gyro's random-walk drift
adds; with compensation the accelerometers hold the tilt, and the I term with it. This file
measures both on the default sensor model while the robot stands for 30 s with an ankle-roll I
term in use, ``attitude.drift_compensation`` on and off: the *wander* of the tilt estimate's
error against MuJoCo's ground truth (the largest change of |estimate - truth| after the filter
settled), and the wander of the I term's integral itself against the true tilt's change. A
constant offset is left out on purpose: the accelerometers' own zero-g bias tilts the fused
estimate by a fixed degree or two, which an I term would hold as a constant lean.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from firmware_bridge.sim.headless import headless_robot
from workbench.acquire.session import load_bias
from workbench.introspect.program import Program

STAND_S = 30.0
SETTLED_S = 5.0  # calibration (0.5 s) and the filter's 1/kp = 1 s pull are long over
SEEDS = (0, 1)
KI = -0.5  # balance.ankle_roll.ki: rad of correction per rad of tilt
I_LIMIT = 0.1  # balance.i_limit, the default


@dataclass(frozen=True)
class Wander:
    estimate_deg: float  # largest change of |estimate - truth| (roll and pitch) after settling
    i_term_deg: float  # largest gap between the I term's integral and the true roll's change
    i_clamped: bool  # the integral reached its anti-windup bound (the gap is then a floor)


def stand_wander(library_path: Path, seed: int, compensation: bool) -> Wander:
    """How far the tilt estimate and an ankle-roll I term wander in a 30 s stand."""
    program = Program.load(library_path, use_cache=False)
    with headless_robot(library_path, seed=seed) as (robot, link):
        bias = load_bias(program, link.hello)
        roll_at = program.resolve("attitude_state.roll").address + bias
        pitch_at = program.resolve("attitude_state.pitch").address + bias
        integral_at = program.resolve(  # pid[BALANCE_ANKLE_ROLL]
            "balance_state.pid[1].integral").address + bias
        link.param_set("attitude.drift_compensation", int(compensation))
        # An I term in use, the sign of the default ankle-roll P gain.
        link.param_set("balance.ankle_roll.ki", KI)
        errors, gaps, integrals = [], [], []
        for cycle in range(round(STAND_S * 100)):
            robot.advance_us(10_000)
            if cycle % 10 == 9 and (cycle + 1) / 100 >= SETTLED_S:
                roll, = struct.unpack("<f", link.read_memory(roll_at, 4))
                pitch, = struct.unpack("<f", link.read_memory(pitch_at, 4))
                integral, = struct.unpack("<f", link.read_memory(integral_at, 4))
                truth = robot.ground_truth()
                assert not truth.fallen
                errors.append(math.hypot(math.degrees(roll) - truth.roll_deg,
                                         math.degrees(pitch) - truth.pitch_deg))
                # E sums minus the roll's change: E + roll is constant while it is true.
                gaps.append(math.degrees(integral) + truth.roll_deg)
                integrals.append(integral)
    e, g = np.array(errors), np.array(gaps)
    bound = I_LIMIT / abs(KI)
    return Wander(float(np.abs(e - e[0]).max()), float(np.abs(g - g[0]).max()),
                  bool(np.max(np.abs(integrals)) >= bound * 0.999))


def test_drift_compensation_holds_the_tilt_estimate_that_an_i_term_integrates(
        sim_library: Path) -> None:
    for seed in SEEDS:
        on = stand_wander(sim_library, seed, compensation=True)
        off = stand_wander(sim_library, seed, compensation=False)
        # Measured (30 s, seeds 0 and 1): the estimate wandered 0.84 and 1.04 degrees with
        # compensation, 27.6 and 18.1 without (ratios 33 and 17). Asserted: a factor 5, the
        # compensated estimate within 3 degrees of where it settled, and the drift alone
        # moving the other past 8. The drift is a random walk, so the ratio depends on the
        # seed: seeds 2..4 gave ratios 25, 24 and 5.9 (off 6.9 degrees) in an earlier build,
        # so other seeds need other bounds; near 25 degrees the uncompensated error is cut
        # short by attitude.realign_deg.
        assert off.estimate_deg >= 5.0 * on.estimate_deg, (seed, on, off)
        assert on.estimate_deg < 3.0, (seed, on)
        assert off.estimate_deg > 8.0, (seed, off)
        # The I term itself (the gap between its integral and the true roll's change):
        # measured 0.49 and 1.38 degrees with compensation, 13.5 (at its anti-windup bound,
        # so a floor) and 7.1 without. Asserted: a factor 3 and within 2.5 degrees with it.
        # (Summed from the rate instead of the fused tilt's change, as the first version of
        # balance.c did, the I term wandered 1.0 to 3.2 degrees with compensation.)
        assert off.i_term_deg >= 3.0 * on.i_term_deg, (seed, on, off)
        assert on.i_term_deg < 2.5 and not on.i_clamped, (seed, on)
