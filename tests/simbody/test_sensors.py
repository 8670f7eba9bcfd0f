"""The IMU's ADC counts: scale, bias, noise, drift, clipping, rate and determinism."""

from __future__ import annotations

import math

import numpy as np

from firmware_bridge.simbody.sensors import ImuAdc, ImuAdcSpec


def run(adc: ImuAdc, seconds: float, gyro: tuple[float, float, float] = (0.0, 0.0, 0.0),
        accel: tuple[float, float, float] = (0.0, 0.0, 9.81), step: float = 0.002,
        batch: int = 5) -> np.ndarray:
    """Feed constant truth in physics steps, taking samples every ``batch`` steps."""
    truth = np.array([*gyro, *accel])
    n_steps = round(seconds / step)
    out = []
    for first in range(0, n_steps, batch):
        ends = step * (np.arange(first, min(first + batch, n_steps)) + 1)
        out.append(adc.sample_steps(ends, np.tile(truth, (len(ends), 1))))
    return np.concatenate(out)


def test_sample_rate_is_the_adc_rate() -> None:
    adc = ImuAdc(seed=1)
    adc.restart(adc.spec.sample_rate_hz ** -1)
    samples = run(adc, 1.0)
    assert samples.shape == (4000, 6)
    assert samples.dtype == np.uint16


def test_levels_and_noise_match_the_spec_at_rest() -> None:
    spec = ImuAdcSpec(gyro_drift_counts_per_sqrt_s=0.0)
    adc = ImuAdc(seed=7, spec=spec)
    samples = run(adc, 5.0).astype(float)
    gyro_zero = spec.gyro_zero_counts + adc.bias_counts[:3]
    accel_level = spec.accel_zero_counts + adc.bias_counts[3:] + np.array(
        [0.0, 0.0, 9.81 * spec.accel_counts_per_m_s2])
    # 20,000 samples: the means sit within a few hundredths of a count of the model.
    assert np.allclose(samples[:, :3].mean(axis=0), gyro_zero, atol=0.1)
    assert np.allclose(samples[:, 3:].mean(axis=0), accel_level, atol=0.1)
    # Rounding adds 1/12 count^2 of variance to the analogue noise.
    expected = np.sqrt(np.array([spec.gyro_noise_counts] * 3 + [spec.accel_noise_counts] * 3)
                       ** 2 + 1 / 12)
    assert np.allclose(samples.std(axis=0), expected, rtol=0.05)
    # About 1 g is 93 counts on a 3.3 V ADC with 300 mV/g.
    assert 90 < spec.accel_counts_per_m_s2 * 9.81 < 96


def test_gyro_scale() -> None:
    spec = ImuAdcSpec(gyro_drift_counts_per_sqrt_s=0.0)
    rest = run(ImuAdc(seed=3, spec=spec), 1.0).astype(float).mean(axis=0)
    turning = run(ImuAdc(seed=3, spec=spec), 1.0, gyro=(0.5, -0.5, 1.0)).astype(float)
    delta = turning.mean(axis=0)[:3] - rest[:3]
    assert np.allclose(delta, np.array([0.5, -0.5, 1.0]) * spec.gyro_counts_per_rad_s, atol=0.2)
    # 5 mV per deg/s on a 3.3 V, 10-bit ADC: 1.55 counts per deg/s.
    assert math.isclose(spec.gyro_counts_per_rad_s * math.pi / 180, 1.5515, rel_tol=1e-3)


def test_gyro_drift_is_a_random_walk_of_the_stated_size() -> None:
    spec = ImuAdcSpec(sample_rate_hz=100.0)  # the walk's size does not depend on the rate
    finals = []
    for seed in range(300):
        adc = ImuAdc(seed=seed, spec=spec)
        run(adc, 30.0, step=0.01, batch=100)
        finals.append(adc.gyro_drift_counts)
    finals_arr = np.array(finals)
    expected = spec.gyro_drift_counts_per_sqrt_s * math.sqrt(30.0)
    assert np.allclose(finals_arr.std(axis=0), expected, rtol=0.15)
    assert np.all(np.abs(finals_arr.mean(axis=0)) < 0.3 * expected)


def test_clipped_to_ten_bits() -> None:
    adc = ImuAdc(seed=1)
    high = run(adc, 0.1, gyro=(100.0, -100.0, 0.0), accel=(200.0, -200.0, 9.81))
    assert high[:, 0].min() == 1023 and high[:, 3].min() == 1023
    assert high[:, 1].max() == 0 and high[:, 4].max() == 0


def test_same_seed_same_samples_whatever_the_batching() -> None:
    a = run(ImuAdc(seed=42), 0.5, batch=1)
    b = run(ImuAdc(seed=42), 0.5, batch=5)
    c = run(ImuAdc(seed=43), 0.5, batch=5)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
