"""Multiplicity: family-wise p-values of several correlated tests of one residual (aerowarp.fit.diagnose, step 4).

Bonferroni (k p) treats the k candidate tests as if they could each be fooled by a different part of the noise;
the candidates' signatures mostly point the same way (bond effects move the same stresses), so their t
statistics are correlated and the chance that the best of them reaches p by chance is well below k p. The
single-step min-P adjustment (Westfall & Young 1993, *Resampling-based multiple testing*, Algorithm 2.5) uses
that correlation and keeps the family-wise false-positive rate at the level asked.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
from scipy import stats

MIN_P_DRAWS = 200_000
"""Monte Carlo draws of the joint null [1]: the adjusted p-value's standard error is below 2.3e-4 at p = 0.01."""
MIN_P_RESOLVED_DRAWS = 10
"""Null draws [1] at or below a p-value under which the Monte Carlo cannot size its adjustment (p~ below ~5e-5):
there the Bonferroni bound k p is reported, an upper bound."""


def correlation_sqrt(correlation: np.ndarray) -> np.ndarray:
    """A matrix L with L L^T = ``correlation`` (symmetric eigen-square-root, so a singular one is fine)."""
    values, vectors = np.linalg.eigh(np.asarray(correlation, float))
    return vectors * np.sqrt(np.clip(values, 0.0, None))


def min_p_adjusted(p_values: Sequence[float], correlation: np.ndarray, sides: Sequence[int],
                   draws: int = MIN_P_DRAWS, seed: int = 0) -> np.ndarray:
    """Single-step min-P adjusted p-values [1]: p~ = P(min_j P_j <= p) for each p of ``p_values`` (the family's
    own, or any), when no effect is missing, the k test statistics jointly Gaussian with ``correlation`` (k x k)
    and P_j each one's own p-value, one-sided towards ``sides[j]`` (+1 or -1) or two-sided (0). Monte Carlo on
    ``draws`` draws from a fixed ``seed`` (deterministic), kept between the exact bounds p and min(1, k p)
    (Bonferroni), and Bonferroni's where fewer than :data:`MIN_P_RESOLVED_DRAWS` draws reach p: equal to Sidak's
    1 - (1 - p)^k for independent tests and to p for k identical ones."""
    p = np.asarray(p_values, float)
    k = len(sides)
    if k <= 1:
        return p.copy()
    rng = np.random.default_rng(seed)
    z = rng.standard_normal((draws, k)) @ correlation_sqrt(correlation).T
    side = np.asarray(sides, int)
    null_p = np.where(side == 0, 2.0 * stats.norm.sf(np.abs(z)), stats.norm.sf(np.where(side == 0, 1, side) * z))
    smallest = np.sort(null_p.min(axis=1))
    reached = np.searchsorted(smallest, p, side="right")
    bonferroni = np.minimum(1.0, k * p)
    return np.where(reached >= MIN_P_RESOLVED_DRAWS, np.clip(reached / draws, p, bonferroni), bonferroni)
