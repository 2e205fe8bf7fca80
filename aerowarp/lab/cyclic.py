"""Cyclic (loading–unloading) compression: per-cycle hysteresis energy, recovered and permanent strain.

Thesis §6.1 (Figure 17): a specimen loaded and unloaded six times recovers fully in the elastic region,
shows a hysteresis loop in the plastic region, and hardly recovers beyond ~60 % strain.
A cycle is one loading branch (strain increasing) and the unloading branch after it (strain decreasing).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError

_SOURCE = "aerowarp.lab.cyclic"


@dataclass(frozen=True)
class Cycle:
    """One loading–unloading cycle. Strains [1], stress [Pa], energy per unit volume [J/m³]."""

    index: int
    strain_start: float         # strain at the start of the loading branch
    strain_peak: float          # largest strain of the cycle
    stress_peak_pa: float       # stress at the largest strain
    strain_end: float           # strain at the end of the unloading branch
    hysteresis_energy_j_m3: float  # ∫σ dε along loading and unloading: work absorbed in the cycle
    recovered_strain: float     # strain_peak − strain_end
    permanent_strain: float     # strain_end: accumulated permanent strain after the cycle
    recovery_fraction: float    # recovered_strain / (strain_peak − strain_start)


def turning_points(strain, min_reversal: float | None = None) -> np.ndarray:
    """Indices of the strain's turning points: where it reverses by more than ``min_reversal`` [1].

    Default ``min_reversal``: 1 % of the strain range, so that noise does not split a branch.
    Index 0 is always the first entry; the last extreme of the record is the last entry.
    """
    eps = np.asarray(strain, dtype=float)
    threshold = 0.01 * float(np.ptp(eps)) if min_reversal is None else float(min_reversal)
    points, direction, extreme = [0], 0, 0
    for i in range(1, eps.size):
        if direction == 0:
            if abs(eps[i] - eps[0]) > threshold:
                direction, extreme = (1 if eps[i] > eps[0] else -1), i
        elif direction * (eps[i] - eps[extreme]) >= 0:
            extreme = i
        elif abs(eps[extreme] - eps[i]) > threshold:
            points.append(extreme)
            direction, extreme = -direction, i
    if extreme != points[-1]:
        points.append(extreme)
    return np.array(points)


def cycles(strain, stress_pa, min_reversal: float | None = None) -> list[Cycle]:
    """Split a loading–unloading record into cycles and measure each (see :class:`Cycle`)."""
    eps = np.asarray(strain, dtype=float).ravel()
    sig = np.asarray(stress_pa, dtype=float).ravel()
    if eps.size != sig.size or eps.size < 3 or not (np.all(np.isfinite(eps)) and np.all(np.isfinite(sig))):
        raise InputError(_SOURCE, "curve", "needs equal-length, finite strain and stress arrays of >= 3 points",
                         "pass the whole cyclic record")
    turns = turning_points(eps, min_reversal)
    out: list[Cycle] = []
    k = 0
    # A cycle starts at a strain minimum (or the start), peaks at the next maximum, ends at the next minimum.
    while k + 1 < turns.size:
        start, peak = turns[k], turns[k + 1]
        if eps[peak] <= eps[start]:
            k += 1
            continue
        end = turns[k + 2] if k + 2 < turns.size else peak
        if end == peak:
            break  # a final loading branch without unloading is not a cycle
        path = slice(start, end + 1)
        energy = float(np.trapezoid(sig[path], eps[path]))
        loaded = eps[peak] - eps[start]
        recovered = eps[peak] - eps[end]
        out.append(Cycle(len(out), float(eps[start]), float(eps[peak]), float(sig[peak]), float(eps[end]),
                         energy, float(recovered), float(eps[end]),
                         float(recovered / loaded) if loaded > 0 else float("nan")))
        k += 2
    return out
