"""Uniaxial compression: modulus from the initial linear part, strength, failure strain, stress at strains.

All functions are pure numpy. Inputs are engineering strain [1] and engineering stress [Pa], compression
positive (thesis §4.1: load / original area, displacement / original height). They work on measured
curves and on noisy simulated curves alike.

Thesis §6.1: "Young's modulus in compression was evaluated from the slope of the initial linear part
(at <4% strain) of the stress-strain curve"; hence the default ``max_strain=0.04``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.signal import savgol_filter

from ..errors import InputError

THESIS_LINEAR_BOUND = 0.04
"""Upper strain bound [1] of the thesis's modulus fit (§6.1, '<4% strain')."""

_SOURCE = "aerowarp.lab.compression"


@dataclass(frozen=True)
class LinearFit:
    """Least-squares line ``stress = modulus_pa * strain + intercept_pa`` over a strain range."""

    modulus_pa: float      # slope [Pa]
    intercept_pa: float    # stress at zero strain [Pa]
    strain_min: float      # first strain used [1]
    strain_max: float      # last strain used [1]
    n_points: int          # points in the fit
    r_squared: float       # coefficient of determination [1]


def _as_curve(strain, stress_pa, name: str = "curve") -> tuple[np.ndarray, np.ndarray]:
    eps = np.asarray(strain, dtype=float).ravel()
    sig = np.asarray(stress_pa, dtype=float).ravel()
    if eps.size != sig.size:
        raise InputError(_SOURCE, name, f"strain has {eps.size} points but stress_pa has {sig.size}",
                         "pass arrays of equal length")
    if eps.size < 2:
        raise InputError(_SOURCE, name, f"needs at least 2 points, got {eps.size}", "pass a longer curve")
    if not (np.all(np.isfinite(eps)) and np.all(np.isfinite(sig))):
        raise InputError(_SOURCE, name, "contains NaN or infinite values", "remove or repair those points")
    return eps, sig


def _line(eps: np.ndarray, sig: np.ndarray) -> LinearFit:
    if eps.size < 2 or np.ptp(eps) == 0.0:
        raise InputError(_SOURCE, "strain", "fewer than 2 distinct strains in the fitting range",
                         "widen the range (max_strain) or pass a denser curve")
    slope, intercept = np.polyfit(eps, sig, 1)
    residual = sig - (slope * eps + intercept)
    total = np.sum((sig - sig.mean()) ** 2)
    r2 = 1.0 - float(np.sum(residual ** 2) / total) if total > 0 else 1.0
    return LinearFit(float(slope), float(intercept), float(eps.min()), float(eps.max()), int(eps.size), r2)


def _loading_branch(eps: np.ndarray, sig: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The curve up to and including the peak stress (the pre-failure loading branch)."""
    peak = int(np.argmax(sig))
    return eps[: peak + 1], sig[: peak + 1]


def _noise_residual(stress_pa: np.ndarray) -> np.ndarray:
    """Stress minus a Savitzky–Golay smoothing (window ~5 % of the points, at least 5, quadratic) [Pa]."""
    sig = np.asarray(stress_pa, dtype=float)
    if sig.size < 7:
        return np.zeros_like(sig)
    window = max(5, (sig.size // 20) | 1)
    window = min(window, sig.size - (1 - sig.size % 2))
    return sig - savgol_filter(sig, window, 2, mode="interp")


def _robust_std(values: np.ndarray) -> float:
    return float(1.4826 * np.median(np.abs(values - np.median(values)))) if values.size else 0.0


def noise_level(stress_pa) -> float:
    """Robust noise amplitude [Pa]: 1.4826·MAD of the stress about a Savitzky–Golay smoothing.

    A noise-free piecewise-linear curve gives (nearly) zero, so the linear-region detection is then exact.
    """
    return _robust_std(_noise_residual(stress_pa))


def linear_region_end(strain, stress_pa, min_points: int = 5, tolerance: float = 1e-6,
                      min_strain: float = 0.0) -> float:
    """Strain [1] at which the initial linear part ends, detected automatically.

    The prefix of the loading branch (points with strain ≥ ``min_strain`` up to the peak stress) grows
    point by point and is fitted by least squares. The linear part ends before the first prefix whose
    trailing block (the last ~10 % of its points, at least 3) misses the line on average by more than
    3 × the noise of such a block average plus ``tolerance``·max|stress|, provided the miss persists for
    as many further points. The block noise is measured on the data (the Savitzky–Golay residual averaged
    over blocks), so correlated noise of simulated curves does not stop the detection early. A noise-free
    bilinear curve ends exactly at its knee.
    """
    eps, sig = _as_curve(strain, stress_pa)
    eps, sig = _loading_branch(eps, sig)
    keep = eps >= min_strain
    eps, sig = eps[keep], sig[keep]
    n = eps.size
    if n <= min_points:
        return float(eps[-1]) if n else float(min_strain)
    residual = _noise_residual(sig)
    block_noise: dict[int, float] = {}
    scale = float(np.max(np.abs(sig)))
    s_x = np.concatenate([[0.0], np.cumsum(eps)])
    s_y = np.concatenate([[0.0], np.cumsum(sig)])
    s_xx = np.concatenate([[0.0], np.cumsum(eps * eps)])
    s_xy = np.concatenate([[0.0], np.cumsum(eps * sig)])
    s_r = np.concatenate([[0.0], np.cumsum(residual)])
    last_good, misses = n - 1, 0
    for k in range(min_points - 1, n):
        m = k + 1
        denom = m * s_xx[m] - s_x[m] ** 2
        if denom <= 0.0:
            continue
        slope = (m * s_xy[m] - s_x[m] * s_y[m]) / denom
        intercept = (s_y[m] - slope * s_x[m]) / m
        block = int(round(1.2 ** round(np.log(max(3, m // 10)) / np.log(1.2))))  # geometric grid of sizes
        block = min(max(block, 3), m)
        if block not in block_noise:
            means = (s_r[block:] - s_r[:-block]) / block
            block_noise[block] = _robust_std(means)
        miss = ((s_y[m] - s_y[m - block]) - slope * (s_x[m] - s_x[m - block])) / block - intercept
        if abs(miss) > 3.0 * block_noise[block] + tolerance * scale:
            if misses == 0:
                last_good = k - 1
            misses += 1
            if misses >= block:
                return float(eps[max(last_good, min_points - 1)])
        else:
            misses = 0
    return float(eps[last_good if misses else n - 1])


def initial_modulus_fit(strain, stress_pa, max_strain: float | None = THESIS_LINEAR_BOUND,
                        min_strain: float = 0.0) -> LinearFit:
    """The least-squares line of the initial linear part (see :func:`initial_modulus`).

    ``min_strain`` [1] excludes a toe (seating) region below that strain from the fit and the detection.
    """
    eps, sig = _as_curve(strain, stress_pa)
    eps, sig = _loading_branch(eps, sig)
    if max_strain is None:
        bound = linear_region_end(eps, sig, min_strain=min_strain)
    else:
        if not np.isfinite(max_strain) or max_strain <= 0:
            raise InputError(_SOURCE, "max_strain", f"must be a positive strain, got {max_strain!r}",
                             "pass e.g. 0.04 (4 %), or None for automatic detection")
        bound = float(max_strain)
    keep = (eps <= bound) & (eps >= min_strain)
    return _line(eps[keep], sig[keep])


def initial_modulus(strain, stress_pa, max_strain: float | None = THESIS_LINEAR_BOUND,
                    min_strain: float = 0.0) -> float:
    """Young's modulus [Pa]: least-squares slope of stress [Pa] against strain [1] in the linear part.

    ``max_strain`` [1]: use the points of the loading branch (up to the peak) with strain ≤ max_strain
    (thesis §6.1: < 4 %). ``None``: detect the linear region automatically (:func:`linear_region_end`).
    ``min_strain`` [1]: ignore a toe region below this strain.
    """
    return initial_modulus_fit(strain, stress_pa, max_strain, min_strain).modulus_pa


def strength(strain, stress_pa) -> tuple[float, float]:
    """Compressive strength [Pa] (the maximum stress) and the strain [1] at which it occurs."""
    eps, sig = _as_curve(strain, stress_pa)
    peak = int(np.argmax(sig))
    return float(sig[peak]), float(eps[peak])


def failure_strain(strain, stress_pa, drop_fraction: float | None = None) -> float:
    """Strain [1] at macroscopic failure.

    ``drop_fraction=None``: the strain at the maximum stress (the thesis's crosslinked specimens shatter
    at their peak load, Table 1). Otherwise the first strain after the peak at which the stress has
    fallen to ``(1 - drop_fraction)·peak``, linearly interpolated; NaN if it never falls that far.
    """
    eps, sig = _as_curve(strain, stress_pa)
    peak = int(np.argmax(sig))
    if drop_fraction is None:
        return float(eps[peak])
    if not 0.0 < drop_fraction < 1.0:
        raise InputError(_SOURCE, "drop_fraction", f"must lie in (0, 1), got {drop_fraction!r}",
                         "pass e.g. 0.5 for a 50 % load drop, or None for the strain at the peak")
    level = (1.0 - drop_fraction) * sig[peak]
    below = np.nonzero(sig[peak:] <= level)[0]
    if below.size == 0:
        return float("nan")
    j = peak + int(below[0])
    s0, s1, e0, e1 = sig[j - 1], sig[j], eps[j - 1], eps[j]
    return float(e1 if s1 == s0 else e0 + (level - s0) * (e1 - e0) / (s1 - s0))


def stress_at(strain, stress_pa, strains) -> np.ndarray:
    """Stress [Pa] at the given strains [1], by linear interpolation on the first crossing of each
    strain along the curve; NaN outside the strain range of the curve."""
    eps, sig = _as_curve(strain, stress_pa)
    targets = np.atleast_1d(np.asarray(strains, dtype=float))
    out = np.full(targets.shape, np.nan)
    lo, hi = np.minimum(eps[:-1], eps[1:]), np.maximum(eps[:-1], eps[1:])
    for i, target in enumerate(targets):
        hits = np.nonzero((lo <= target) & (target <= hi))[0]
        if hits.size == 0 or not np.isfinite(target):
            continue
        j = int(hits[0])
        de = eps[j + 1] - eps[j]
        out[i] = sig[j] if de == 0.0 else sig[j] + (target - eps[j]) * (sig[j + 1] - sig[j]) / de
    return out
