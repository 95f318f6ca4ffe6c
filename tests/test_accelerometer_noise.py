"""Noise: spectrum against its density, rms against sigma, seeds, ratiometric scaling."""
from __future__ import annotations

import math

import numpy as np
import pytest

from accel_helpers import ou_psd_one_sided, run, typical, welch

H = 0.001  # 1 kHz sampling, 20x the bandwidth: aliasing lifts the low-f PSD by < 1 %
N = 2**19


@pytest.fixture(scope="module")
def noise_run(accelerometer_fmu):
    """One long noise-only run at the typical values (about 524 s of simulated time)."""
    from harness.fmu import Instance

    inst = Instance(accelerometer_fmu, name="noise", start={"seed": 7})
    try:
        out = run(inst, N, H, ["ax_out", "ay_out", "az_out"])
    finally:
        inst.close()
    return out


@pytest.mark.parametrize("i,density", [(0, 150e-6), (1, 150e-6), (2, 300e-6)])
def test_psd_well_below_bandwidth_equals_density_squared(noise_run, i, density):
    bw = 50.0
    tau = 1 / (2 * math.pi * bw)
    sigma = density * math.sqrt(math.pi / 2 * bw)
    f, psd = welch(noise_run[:, i], 1 / H, 4096)
    # well below the 50 Hz bandwidth the one-sided PSD is flat at density^2
    flat = (f >= 0.2) & (f <= 5.0)
    assert np.mean(psd[flat]) == pytest.approx(density**2, rel=0.05)
    # and over a wider band it follows the sampled process's exact spectrum
    band = (f >= 0.2) & (f <= 20.0)
    expected = ou_psd_one_sided(f[band], sigma, tau, H)
    assert expected[0] == pytest.approx(density**2, rel=0.01)
    assert np.mean(psd[band] / expected) == pytest.approx(1.0, rel=0.05)


@pytest.mark.parametrize("i,density", [(0, 150e-6), (1, 150e-6), (2, 300e-6)])
def test_rms_equals_sigma(noise_run, i, density):
    sigma = density * math.sqrt(math.pi / 2 * 50.0)
    assert np.std(noise_run[:, i]) == pytest.approx(sigma, rel=0.03)
    assert abs(np.mean(noise_run[:, i])) < 5 * sigma / math.sqrt(N / 2)


def test_channels_are_uncorrelated(noise_run):
    c = np.corrcoef(noise_run.T)
    assert np.all(np.abs(c[np.triu_indices(3, 1)]) < 0.02)


def test_same_seed_same_output_other_seed_other_output(accelerometer):
    a = run(accelerometer(name="a", seed=11), 200, 0.01)
    b = run(accelerometer(name="b", seed=11), 200, 0.01)
    c = run(accelerometer(name="c", seed=12), 200, 0.01)
    assert np.array_equal(a, b)
    assert not np.any(a[:, :3] == c[:, :3])


def test_noise_density_in_g_falls_as_one_over_supply(accelerometer):
    """Noise is constant in volts: at twice Vs the same seed gives half the noise in g."""
    p = typical() | {"supply_reference": 3.0}
    lo = run(accelerometer(name="lo", **p, supply_voltage=1.8, seed=5), 4000, H)
    hi = run(accelerometer(name="hi", **p, supply_voltage=3.6, seed=5), 4000, H)
    # same normals, sigma_i scales with Vs_ref / Vs: an exact ratio, sample by sample
    assert hi[:, :3] == pytest.approx(lo[:, :3] * (1.8 / 3.6), rel=1e-9, abs=1e-15)
    # and in volts the noise is the same
    assert (hi[:, 3:] - 1.8) == pytest.approx((lo[:, 3:] - 0.9), rel=1e-9, abs=1e-12)


def test_noise_off_means_exact_readings(accelerometer):
    out = run(accelerometer(noise_enabled=False), 100, 0.01)
    assert np.all(out[:, :3] == 0.0) and np.all(out[:, 3:] == 1.5)
