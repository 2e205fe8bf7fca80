"""Compression analyses on synthetic curves with known answers (thesis §4.1, §6.1)."""

import numpy as np
import pytest

from aerowarp.errors import InputError
from aerowarp.lab import compression, convert


def bilinear(e1=128e6, e2=20e6, knee=0.05, end=0.3, n=301):
    strain = np.linspace(0.0, end, n)
    stress = np.where(strain <= knee, e1 * strain, e1 * knee + e2 * (strain - knee))
    return strain, stress


def test_bilinear_gives_its_modulus_exactly_with_the_thesis_bound_and_automatically():
    strain, stress = bilinear()
    assert compression.initial_modulus(strain, stress) == pytest.approx(128e6, rel=1e-12)
    assert compression.initial_modulus(strain, stress, max_strain=None) == pytest.approx(128e6, rel=1e-12)
    assert compression.linear_region_end(strain, stress) == pytest.approx(0.05)


def test_intercept_does_not_bias_the_slope():
    strain, stress = bilinear()
    assert compression.initial_modulus(strain, stress + 1e6, max_strain=0.04) == pytest.approx(128e6, rel=1e-12)


def test_automatic_detection_tolerates_noise():
    strain, stress = bilinear(n=1001)
    rng = np.random.default_rng(1)
    noisy = stress + rng.normal(0.0, 0.02 * 128e6 * 0.05, strain.size)   # 2 % of the knee stress
    fit = compression.initial_modulus_fit(strain, noisy, max_strain=None)
    assert fit.modulus_pa == pytest.approx(128e6, rel=0.03)
    assert 0.035 < fit.strain_max < 0.07


def test_automatic_detection_on_an_aerogel_like_curve_stops_before_the_plateau():
    strain = np.linspace(0.0, 0.77, 771)
    stress = np.minimum(128e6 * strain, 5.12e6 + 5e6 * (strain - 0.04)) + 180e6 * (strain / 0.77) ** 8
    fit = compression.initial_modulus_fit(strain, stress, max_strain=None)
    assert fit.strain_max <= 0.041
    assert fit.modulus_pa == pytest.approx(128e6, rel=1e-3)


def test_strength_failure_strain_and_stress_at():
    strain = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    stress = np.array([0.0, 10e6, 30e6, 12e6, 2e6])
    assert compression.strength(strain, stress) == (30e6, 0.2)
    assert compression.failure_strain(strain, stress) == 0.2
    # falls to 50 % of 30 MPa (15 MPa) between 0.2 and 0.3: 0.2 + 15/18 * 0.1
    assert compression.failure_strain(strain, stress, drop_fraction=0.5) == pytest.approx(0.2 + 15 / 18 * 0.1)
    assert np.isnan(compression.failure_strain(strain, stress, drop_fraction=0.99))
    got = compression.stress_at(strain, stress, [0.05, 0.25, -0.1, 0.5])
    assert got[:2] == pytest.approx([5e6, 21e6])
    assert np.isnan(got[2]) and np.isnan(got[3])


def test_bad_arrays_raise_input_error():
    with pytest.raises(InputError):
        compression.initial_modulus([0.0, np.nan], [0.0, 1.0])
    with pytest.raises(InputError):
        compression.initial_modulus([0.0, 0.1], [0.0, 1.0, 2.0])
    with pytest.raises(InputError):
        compression.initial_modulus([0.0, 0.1, 0.2], [0.0, 1.0, 2.0], max_strain=-1)


def test_conversion_with_machine_compliance_recovers_the_specimen_law():
    height, diameter, compliance = 0.03, 0.015, 3e-7
    strain = np.linspace(0.0, 0.1, 101)
    stress = 100e6 * strain
    area = convert.circle_area(diameter)
    assert area == pytest.approx(np.pi * 0.015 ** 2 / 4)
    load = stress * area
    crosshead = strain * height + compliance * load
    got_strain, got_stress = convert.compression_stress_strain(crosshead, load, height, area, compliance)
    np.testing.assert_allclose(got_strain, strain, atol=1e-15)
    np.testing.assert_allclose(got_stress, stress)
    # without the correction the modulus is too low by the compliance in series
    raw_strain, _ = convert.compression_stress_strain(crosshead, load, height, area)
    apparent = compression.initial_modulus(raw_strain, got_stress)
    expected = 1.0 / (1.0 / 100e6 + compliance * area / height)
    assert apparent == pytest.approx(expected, rel=1e-10)


def test_automatic_detection_tolerates_correlated_noise_of_simulated_curves():
    strain = np.linspace(0.0, 0.3, 3001)
    stress = np.minimum(128e6 * strain, 5.12e6 + 10e6 * (strain - 0.04))
    rng = np.random.default_rng(0)
    smooth = np.convolve(rng.normal(0, 1, strain.size), np.ones(30) / np.sqrt(30), "same")
    noisy = stress + 0.02 * 5.12e6 * (0.5 * smooth + np.sin(2000 * strain))   # 2 % of the yield stress
    fit = compression.initial_modulus_fit(strain, noisy, max_strain=None)
    # over 20 seeds this noise gives -3 % .. +0.2 %: the detection overshoots the knee slightly
    assert fit.modulus_pa == pytest.approx(128e6, rel=0.035)
    assert 0.035 < fit.strain_max < 0.05


def test_a_toe_region_is_excluded_with_min_strain():
    strain = np.linspace(0.0, 0.3, 3001)
    toe = np.where(strain < 0.005, 128e6 * strain ** 2 / 0.01, 128e6 * (strain - 0.0025))
    stress = np.minimum(toe, 5e6 + 10e6 * (strain - 0.04))
    assert compression.initial_modulus(strain, stress, None, min_strain=0.006) == pytest.approx(128e6, rel=1e-9)
    assert compression.initial_modulus(strain, stress, 0.04, min_strain=0.006) == pytest.approx(128e6, rel=1e-9)
