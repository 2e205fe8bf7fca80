"""Across tests: replicates, power law, specific strength, trends (thesis §6.1, Tables 1-3)."""

import numpy as np
import pytest

from aerowarp.lab import statistics


def test_replicates_use_the_sample_standard_deviation():
    r = statistics.replicate_stats([1.0, 2.0, 3.0, 4.0])
    assert (r.mean, r.n) == (2.5, 4)
    assert r.std == pytest.approx(np.sqrt(5 / 3))
    assert np.isnan(statistics.replicate_stats([7.0]).std)


def test_known_power_law_gives_its_exponent_back():
    rho = np.array([100.0, 180.0, 300.0, 480.0])
    sigma = 3e-5 * rho ** 4.14
    fit = statistics.power_law_fit(rho, sigma)
    assert fit.exponent == pytest.approx(4.14, rel=1e-12)
    assert fit.prefactor == pytest.approx(3e-5, rel=1e-9)
    assert fit.r_squared == pytest.approx(1.0)


def test_specific_strength_and_trends():
    assert statistics.specific_strength(550e6, 1940.0) == pytest.approx(283505.15, rel=1e-6)
    t = statistics.linear_trend([0.0035, 0.035, 0.35], [128e6, 160e6, 192e6], log10_x=True)
    assert t.slope == pytest.approx(32e6)
    t = statistics.linear_trend([21.0, -196.0], [128e6, 450e6])
    assert t.slope == pytest.approx((450e6 - 128e6) / (-196 - 21))
    assert statistics.relative_difference(105.0, 100.0) == pytest.approx(0.05)
