"""Fractal-dimension estimators of aggregates: gyration (mass-radius) and correlation-integral fits.

* ``gyration_dimension``: the cluster mass-radius law N = k0 (Rg / a)^Df over a growth history
  (Sorensen, Aerosol Sci. Technol. 35 (2001) 648, Eq. 1; 3D off-lattice DLCA: Df ~ 1.78, k0 ~ 1.3).
* ``correlation_dimension``: the correlation integral C(r) ~ r^D of one structure
  (Grassberger & Procaccia, Phys. Rev. Lett. 50 (1983) 346), periodic pairs by cKDTree.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.spatial import cKDTree

from ..errors import InputError


@dataclasses.dataclass(frozen=True)
class FractalFit:
    """A power-law fit. ``dimension`` [1], ``prefactor`` [1], ``fit_range`` (lo, hi) in ``fit_range_unit``."""

    dimension: float
    prefactor: float
    fit_range: tuple[float, float]
    fit_range_unit: str
    estimator: str
    points: int


def _line(x: np.ndarray, y: np.ndarray) -> tuple[float, float]:
    """Least-squares slope and intercept of y = intercept + slope x."""
    slope, intercept = np.polyfit(x, y, 1)
    return float(slope), float(intercept)


def gyration_dimension(merge_history: np.ndarray, radius_mean_m: float, min_size: int = 10,
                       max_size: int | None = None, bins_per_decade: int = 10) -> FractalFit:
    """Df and k0 of N = k0 (Rg / a)^Df over the clusters of a growth history.

    ``merge_history`` (K,2): size N [particles] and radius of gyration Rg [m] of each cluster formed;
    ``radius_mean_m`` a [m]: the mean primary radius, so k0 is the usual prefactor. Only clusters with
    min_size <= N <= max_size count; the default max_size is a quarter of the largest cluster, because
    the last merges in a periodic box at finite concentration cross over to the space-filling gel. Clusters are grouped in logarithmic size
    bins (``bins_per_decade``); each bin contributes its mean log N and mean log(Rg/a), so every
    scale weighs the same, and log(Rg/a) is regressed on log N (N is exact, Rg carries the scatter):
    log(Rg/a) = log(N)/Df - log(k0)/Df.
    """
    history = np.asarray(merge_history, np.float64).reshape(-1, 2)
    size, rg = history[:, 0], history[:, 1]
    if max_size is None:
        max_size = int(size.max()) // 4 if size.size else 0
    hi = float(max_size)
    use = (size >= min_size) & (size <= hi) & (rg > 0)
    if use.sum() < 3:
        raise InputError("gyration_dimension", "merge_history",
                         f"holds {int(use.sum())} clusters with {min_size} <= size <= {hi:g}, at least 3 are needed",
                         "grow more particles, or lower min_size")
    log_n, log_r = np.log(size[use]), np.log(rg[use] / radius_mean_m)
    edges = np.arange(math.log10(min_size), math.log10(hi) + 1.0 / bins_per_decade, 1.0 / bins_per_decade)
    which = np.digitize(log_n / math.log(10.0), edges)
    groups = [which == b for b in np.unique(which)]
    x = np.array([log_n[g].mean() for g in groups])
    y = np.array([log_r[g].mean() for g in groups])
    if x.size < 2:
        x, y = log_n, log_r
    slope, intercept = _line(x, y)
    dimension = 1.0 / slope
    return FractalFit(dimension=dimension, prefactor=math.exp(-intercept * dimension),
                      fit_range=(float(min_size), hi), fit_range_unit="particles (cluster size N)",
                      estimator=(f"mass-radius N = k0 (Rg/a)^Df over the merge history, a = {radius_mean_m:.4g} m, "
                                 f"{int(use.sum())} clusters with {min_size} <= N <= {hi:g} in {x.size} log bins "
                                 f"({bins_per_decade}/decade), log(Rg/a) regressed on log N"),
                      points=int(x.size))


def correlation_dimension(positions: np.ndarray, radii: np.ndarray, box: np.ndarray, r_min_m: float,
                          r_max_m: float, periodic: bool = True, samples: int = 16) -> FractalFit:
    """D of the correlation integral C(r) = (pairs closer than r) / N ~ r^D, over [r_min_m, r_max_m] [m].

    Particle centres ``positions`` [m] in the box ``box`` [m] (periodic: minimum-image pairs via
    cKDTree ``boxsize``); ``samples`` log-spaced radii. The prefactor is A in
    C(r) = A (r / r_mean)^D with r_mean the mean of ``radii`` [m] (neighbours per particle).
    """
    positions = np.asarray(positions, np.float64)
    box = np.asarray(box, np.float64)
    if not 0.0 < r_min_m < r_max_m:
        raise InputError("correlation_dimension", "r_min_m", f"the fit range [{r_min_m}, {r_max_m}] m is empty",
                         "give 0 < r_min_m < r_max_m")
    if periodic:
        wrapped = np.mod(positions, box)
        tree = cKDTree(np.where(wrapped >= box, 0.0, wrapped), boxsize=box)
        if r_max_m > 0.5 * box.min():
            raise InputError("correlation_dimension", "r_max_m",
                             f"{r_max_m:.4g} m exceeds half the smallest box edge ({0.5 * box.min():.4g} m)",
                             "lower r_max_m to at most half the box edge (minimum-image limit)")
    else:
        tree = cKDTree(positions)
    r = np.geomspace(r_min_m, r_max_m, samples)
    n = positions.shape[0]
    pairs = (tree.count_neighbors(tree, r) - n) / n  # ordered pairs without self pairs, per particle
    if np.any(pairs <= 0):
        raise InputError("correlation_dimension", "r_min_m", f"no pairs are closer than {r[pairs <= 0][-1]:.4g} m",
                         "raise r_min_m (the fit range starts below the nearest-neighbour distance)")
    r_mean = float(np.mean(radii))
    slope, intercept = _line(np.log(r / r_mean), np.log(pairs))
    return FractalFit(dimension=slope, prefactor=math.exp(intercept), fit_range=(float(r_min_m), float(r_max_m)),
                      fit_range_unit="m (pair distance r)",
                      estimator=(f"correlation integral C(r) = pairs(<r)/N ~ (r/r_mean)^D, {samples} log-spaced r "
                                 f"in [{r_min_m:.4g}, {r_max_m:.4g}] m = [{r_min_m / r_mean:.3g}, "
                                 f"{r_max_m / r_mean:.3g}] r_mean, {'periodic minimum image' if periodic else 'open box'}"),
                      points=samples)
