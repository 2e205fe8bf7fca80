"""Strain regimes detected from a measured stress-strain curve (not fixed strain bounds).

A compression curve of the crosslinked aerogel (thesis Fig. 15, 17) runs through

- ``elastic``: the initial linear part (§6.1: "<4 % strain"), ended where a straight line misses the
  data by more than its noise (:func:`aerowarp.lab.compression.linear_region_end`);
- ``yield``: the knee after it, where the tangent modulus falls from the initial modulus towards the
  plateau's;
- ``plateau``: the low-tangent part, the porous polymer network collapsing;
- ``densification``: from the onset of densification, the strain at the maximum of the energy-absorption
  efficiency eta(eps) = (integral_0^eps sigma de) / sigma(eps) (Li, Mines & Birch 2006; Avalle et al.
  2001), to the peak stress; the granular regime past ~60 % (Fig. 32);
- ``softening``: after the peak stress, where the stress falls by more than ``softening_drop``
  (brittle failure, e.g. at -196 °C, Fig. 20);
- ``unloading``: every point off the loading envelope (unloading and reloading inside a loop, Fig. 17).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.integrate import cumulative_trapezoid
from scipy.signal import savgol_filter

from ..lab.compression import linear_region_end

REGIME_ORDER = ("elastic", "yield", "plateau", "densification", "softening", "unloading")


@dataclasses.dataclass(frozen=True)
class Regimes:
    """Per-point regime labels of one curve, and the strain bounds [1] of each envelope regime."""

    labels: np.ndarray
    bounds: dict

    def names(self) -> list[str]:
        """The regimes present, in loading order."""
        present = set(self.labels.tolist())
        return [name for name in REGIME_ORDER if name in present]

    def summary(self) -> dict:
        return {name: {"strain_from": float(lo), "strain_to": float(hi), "points": int(np.sum(self.labels == name))}
                for name, (lo, hi) in self.bounds.items()} | (
            {"unloading": {"points": int(np.sum(self.labels == "unloading"))}} if np.any(self.labels == "unloading") else {})


def envelope_mask(strain: np.ndarray, tolerance: float | None = None) -> np.ndarray:
    """True where the strain [1] reaches a new maximum (the loading envelope); tolerance defaults to 0.2 % of the range."""
    eps = np.asarray(strain, float)
    tol = 2e-3 * max(float(np.ptp(eps)), 1e-12) if tolerance is None else tolerance
    running = np.maximum.accumulate(eps)
    prior = np.concatenate([[-np.inf], running[:-1]])
    return eps >= prior - tol


def tangent_modulus(strain: np.ndarray, stress_pa: np.ndarray) -> np.ndarray:
    """d sigma / d eps [Pa] of a monotonic branch, from a quadratic Savitzky-Golay smoothing (window ~10 % of the points)."""
    eps, sig = np.asarray(strain, float), np.asarray(stress_pa, float)
    n = eps.size
    if n < 5:
        return np.gradient(sig, eps) if n > 1 else np.zeros(n)
    window = min(max(5, (n // 10) | 1), n if n % 2 else n - 1)
    smooth = savgol_filter(sig, window, 2, mode="interp")
    return np.gradient(smooth, eps)


def densification_onset(strain: np.ndarray, stress_pa: np.ndarray) -> float | None:
    """Strain [1] at the maximum of the energy efficiency eta = W(eps)/sigma(eps), or None when eta peaks at the end.

    A curve that never turns up (no densification) has eta rising to its last point.
    """
    eps, sig = np.asarray(strain, float), np.asarray(stress_pa, float)
    if eps.size < 5:
        return None
    work = cumulative_trapezoid(sig, eps, initial=0.0)
    positive = sig > 1e-6 * np.max(np.abs(sig))
    eta = np.where(positive, work / np.where(positive, sig, 1.0), 0.0)
    k = int(np.argmax(eta))
    if k >= eps.size - max(2, eps.size // 50):
        return None
    return float(eps[k])


def detect_regimes(strain, stress_pa, softening_drop: float = 0.1) -> Regimes:
    """Regime labels for every point of a (possibly cyclic) compression curve; see the module docstring.

    ``strain`` [1], ``stress_pa`` [Pa] in recording order, compression positive; ``softening_drop`` [1]
    is the fall below the peak stress after which the post-peak points count as softening.
    """
    eps, sig = np.asarray(strain, float), np.asarray(stress_pa, float)
    labels = np.full(eps.size, "unloading", dtype=object)
    on_env = envelope_mask(eps)
    on_env &= np.concatenate([[True], eps[1:] > np.maximum.accumulate(eps)[:-1]]) | (np.arange(eps.size) == 0)
    idx = np.flatnonzero(on_env)
    e_env, s_env = eps[idx], sig[idx]
    bounds: dict[str, tuple[float, float]] = {}
    if idx.size < 3:
        labels[idx] = "elastic"
        return Regimes(labels.astype(str), {"elastic": (float(eps.min()), float(eps.max()))} if eps.size else {})
    peak = int(np.argmax(s_env))
    end_loading = peak
    if peak < idx.size - 1 and np.min(s_env[peak:]) < (1.0 - softening_drop) * s_env[peak]:
        labels[idx[peak + 1:]] = "softening"
        bounds["softening"] = (float(e_env[peak]), float(e_env[-1]))
    else:
        end_loading = idx.size - 1
    e_load, s_load = e_env[: end_loading + 1], s_env[: end_loading + 1]
    elastic_end = linear_region_end(e_load, s_load) if e_load.size > 5 else float(e_load[-1])
    onset = densification_onset(e_load, s_load)
    tangent = tangent_modulus(e_load, s_load)
    if onset is not None and onset > elastic_end:
        after = e_load >= onset
        before = (e_load > elastic_end) & (e_load < onset)
        if not (before.any() and np.median(tangent[after]) > np.median(tangent[before])):
            onset = None
    dens_start = onset if onset is not None and onset > elastic_end else float(e_load[-1]) + 1.0
    e0 = float(np.median(tangent[e_load <= elastic_end])) if np.any(e_load <= elastic_end) else float(tangent[0])
    middle = (e_load > elastic_end) & (e_load < dens_start)
    yield_end = elastic_end
    if middle.any():
        mids = np.flatnonzero(middle)
        late = mids[mids.size // 2:]
        e_plateau = float(np.median(tangent[late]))
        if e_plateau < 0.5 * e0:
            threshold = e_plateau + 0.25 * (e0 - e_plateau)
            below = mids[tangent[mids] <= threshold]
            yield_end = float(e_load[below[0]]) if below.size else float(e_load[mids[-1]])
        else:
            yield_end = float(e_load[mids[-1]])
    for k, e in zip(idx[: end_loading + 1], e_load):
        labels[k] = ("elastic" if e <= elastic_end else "yield" if e <= yield_end else
                     "plateau" if e < dens_start else "densification")
    labels = labels.astype(str)
    for name in REGIME_ORDER[:-1]:
        chosen = on_env & (labels == name)
        if chosen.any():
            bounds[name] = (float(eps[chosen].min()), float(eps[chosen].max()))
    return Regimes(labels, dict(sorted(bounds.items(), key=lambda kv: REGIME_ORDER.index(kv[0]))))
