"""Is a compression run quasi-static? The inertial number of the loading (GDR MiDi 2004).

I = rate * d * sqrt(rho / sigma) compares the time a grain takes to rearrange under the stress sigma,
d sqrt(rho / sigma), with the loading time 1 / rate (GDR MiDi, Eur. Phys. J. E 14, 341 (2004); da Cruz
et al., Phys. Rev. E 72, 021309 (2005)). Below ``QUASI_STATIC_LIMIT`` the stress is a property of the
material; above it the platens also measure the momentum they hand to the particles, so the stress
rises with the platen speed and the density, and a modulus read from it is not the material's.
"""

from __future__ import annotations

import numpy as np

QUASI_STATIC_LIMIT = 1e-3
"""I below which granular assemblies behave quasi-statically [1] (da Cruz et al. 2005)."""


def inertial_number(strain_rate_per_s, diameter_m: float, density_kg_m3: float, stress_pa) -> np.ndarray:
    """I = rate [1/s] * d [m] * sqrt(rho [kg/m^3] / |sigma| [Pa]) [1]; infinite where the stress is zero."""
    stress = np.abs(np.asarray(stress_pa, dtype=float))
    with np.errstate(divide="ignore"):
        return np.asarray(strain_rate_per_s, dtype=float) * diameter_m * np.sqrt(density_kg_m3 / stress)


def loading_inertial_numbers(strain, stress_pa, strain_rate_per_s: float, diameter_m: float, density_kg_m3: float,
                             ramp_strain: float, elastic_strain: float) -> dict[str, float]:
    """Median I [1] on the first loading past the speed ramp: up to ``elastic_strain`` (where the modulus
    is read) and over the whole loading; NaN where no such rows exist."""
    strain, stress = np.asarray(strain, float), np.asarray(stress_pa, float)
    first_loading = np.maximum.accumulate(strain) == strain
    first_loading &= np.cumsum(~first_loading) == 0          # stop at the first unloading of a cyclic run
    rows = first_loading & (strain > 2.0 * ramp_strain)
    values = inertial_number(strain_rate_per_s, diameter_m, density_kg_m3, stress)

    def median(mask):
        return float(np.median(values[mask])) if mask.any() else float("nan")

    return {"inertial_number_elastic": median(rows & (strain <= elastic_strain)), "inertial_number_median": median(rows)}


def quasi_static_warning(summary: dict) -> str | None:
    """The advice to print when a run's loading is not quasi-static (None when it is, or unknown)."""
    parts = [f"{name} {summary[key]:.2g}" for name, key in (("up to the modulus strain", "inertial_number_elastic"),
                                                             ("over the loading", "inertial_number_median"))
             if np.isfinite(summary.get(key, np.nan)) and summary[key] >= QUASI_STATIC_LIMIT]
    if not parts:
        return None
    return (f"not quasi-static: inertial number {', '.join(parts)} (>= {QUASI_STATIC_LIMIT:g}); the platen stress "
            "includes the momentum handed to the particles, so it rises with the platen speed. Lower "
            "protocol.platen_speed_m_s and check the curve converges (aerowarp sweep scenes/rate_convergence.toml)")
