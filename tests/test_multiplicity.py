"""The min-P family-wise p-value against its exact limits and against simulated nulls."""

import numpy as np
import pytest
from scipy import stats

from aerowarp.fit.multiplicity import min_p_adjusted


def test_independent_tests_give_sidak_and_identical_ones_give_the_raw_p_value():
    k, p = 6, 0.004
    independent = min_p_adjusted([p] * k, np.eye(k), [1] * k)
    assert independent[0] == pytest.approx(1 - (1 - p) ** k, rel=0.03)
    identical = min_p_adjusted([p, 0.2, 0.5], np.ones((3, 3)), [1, 1, 1])
    assert identical[0] == pytest.approx(p, rel=0.05)            # one test, asked three times
    assert np.all(identical[1:] == pytest.approx([0.2, 0.5], rel=0.02))


def test_the_adjustment_stays_between_the_raw_p_value_and_bonferroni_and_is_deterministic():
    rng = np.random.default_rng(0)
    a = rng.normal(size=(5, 5))
    correlation = np.corrcoef(a @ a.T)
    p = np.array([1e-9, 0.001, 0.01, 0.3, 0.9])
    sides = [1, -1, 0, 1, 0]
    adjusted = min_p_adjusted(p, correlation, sides)
    assert np.all(adjusted >= p) and np.all(adjusted <= np.minimum(1, 5 * p))
    assert adjusted[0] == 5 * p[0]                                # beyond the Monte Carlo's reach: Bonferroni's bound
    assert np.array_equal(adjusted, min_p_adjusted(p, correlation, sides))


def test_the_best_of_correlated_one_sided_t_tests_rejects_at_the_level_asked():
    """Nulls of three correlated statistics (a two-sided one among them): the min-P adjusted p of the best falls
    below alpha in alpha of them, where Bonferroni, ignoring the correlation, rejects fewer."""
    correlation = np.array([[1.0, 0.8, 0.6], [0.8, 1.0, 0.7], [0.6, 0.7, 1.0]])
    sides = np.array([1, 1, 0])
    rng = np.random.default_rng(3)
    z = rng.multivariate_normal(np.zeros(3), correlation, size=4000)
    p = np.where(sides == 0, 2 * stats.norm.sf(np.abs(z)), stats.norm.sf(z))
    alpha = 0.05
    best = p.min(axis=1)
    threshold = min_p_adjusted(np.sort(best), correlation, sides, draws=50_000)
    rejected = np.mean(threshold < alpha)
    assert rejected == pytest.approx(alpha, abs=0.012)
    assert np.mean(3 * best < alpha) < rejected - 0.01
