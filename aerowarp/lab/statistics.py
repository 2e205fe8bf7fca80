"""Statistics across tests: replicates, power-law scaling with density, specific strength, trends.

Thesis §6.1: averages with standard deviations (Tables 1, 2), σ_s ∝ ρ^α with α = 4.14 from Tables 1
and 2, specific compressive strength σ/ρ [N·m/kg] (Table 3), the modulus against strain rate and
temperature.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

_SOURCE = "aerowarp.lab.statistics"


@dataclass(frozen=True)
class Replicates:
    """Mean, sample standard deviation (ddof = 1; NaN for one value) and count, in the values' unit."""

    mean: float
    std: float
    n: int


@dataclass(frozen=True)
class PowerLaw:
    """y = prefactor · x^exponent, fitted by least squares on log y against log x."""

    exponent: float
    prefactor: float   # in units of y / x^exponent
    r_squared: float
    n: int


@dataclass(frozen=True)
class LinearTrend:
    """y = slope · x + intercept (x possibly log10 of the condition), least squares."""

    slope: float
    intercept: float
    r_squared: float
    n: int


def _finite(values, name: str) -> np.ndarray:
    a = np.asarray(values, dtype=float).ravel()
    if a.size == 0 or not np.all(np.isfinite(a)):
        raise InputError(_SOURCE, name, "is empty or contains NaN", "pass finite values")
    return a


def replicate_stats(values) -> Replicates:
    """Mean and sample standard deviation (n − 1 in the denominator) of replicate values."""
    a = _finite(values, "values")
    std = float(np.std(a, ddof=1)) if a.size > 1 else float("nan")
    return Replicates(float(np.mean(a)), std, int(a.size))


def _r2(y: np.ndarray, fit: np.ndarray) -> float:
    total = float(np.sum((y - y.mean()) ** 2))
    return 1.0 - float(np.sum((y - fit) ** 2)) / total if total > 0 else 1.0


def power_law_fit(x, y) -> PowerLaw:
    """Exponent α and prefactor of y = A·x^α (e.g. strength [Pa] against density [kg/m³]).

    Least squares on ln y = ln A + α ln x; with two points it is the exact line through them.
    """
    lx, ly = np.log(_finite(x, "x")), np.log(_finite(y, "y"))
    if lx.size != ly.size:
        raise InputError(_SOURCE, "x", f"x has {lx.size} values and y {ly.size}", "pass pairs")
    if np.unique(lx).size < 2:
        raise InputError(_SOURCE, "x", "needs at least two distinct positive x values",
                         "include tests at two or more densities")
    if not np.all(np.isfinite(lx)) or not np.all(np.isfinite(ly)):
        raise InputError(_SOURCE, "x", "a power law needs positive x and y", "drop zero or negative values")
    alpha, log_a = np.polyfit(lx, ly, 1)
    return PowerLaw(float(alpha), float(np.exp(log_a)), _r2(ly, alpha * lx + log_a), int(lx.size))


def specific_strength(strength_pa, density_kg_m3):
    """Specific strength σ/ρ [N·m/kg = Pa·m³/kg] (thesis Table 3)."""
    rho = np.asarray(density_kg_m3, dtype=float)
    if np.any(~(rho > 0)):
        raise InputError(_SOURCE, "density_kg_m3", "must be positive", "give the density in kg/m³")
    out = np.asarray(strength_pa, dtype=float) / rho
    return float(out) if np.ndim(out) == 0 else out


def linear_trend(x, y, log10_x: bool = False) -> LinearTrend:
    """Least-squares line y = slope·x + intercept; with ``log10_x`` the slope is per decade of x.

    E.g. the modulus [Pa] against temperature [°C] gives Pa/°C; against log10 of the strain rate, Pa per
    decade of strain rate.
    """
    xs, ys = _finite(x, "x"), _finite(y, "y")
    if log10_x:
        if np.any(xs <= 0):
            raise InputError(_SOURCE, "x", "log10 needs positive values", "pass positive strain rates")
        xs = np.log10(xs)
    if np.unique(xs).size < 2:
        raise InputError(_SOURCE, "x", "needs at least two distinct values", "include two or more conditions")
    slope, intercept = np.polyfit(xs, ys, 1)
    return LinearTrend(float(slope), float(intercept), _r2(ys, slope * xs + intercept), int(xs.size))


def relative_difference(recomputed: float, stated: float) -> float:
    """(recomputed − stated) / |stated| [1]; NaN when the stated value is zero or missing."""
    if stated is None or not np.isfinite(stated) or stated == 0 or not np.isfinite(recomputed):
        return float("nan")
    return float((recomputed - stated) / abs(stated))
