"""Three-point bending of a rectangular beam: stress σ = M·c/I, modulus by thesis Eq. 5, bottom strain.

Thesis §4.2 and §6.2: load P [N] at mid-span of a simply supported beam of span L [m], width b [m] and
thickness h [m]. Appendix A accounts for shear with Castigliano's theorem and gives (Eq. 5)

    E = P L³ / (48 I Δ) · [1 + 48(1+ν)/5 · (h/L)²],   I = b h³ / 12.

Note on the coefficient: Appendix A takes the shear strain energy as 3P²L/(5AG); the textbook value for a
central load (shear force P/2, form factor 6/5) is 3P²L/(20AG), which gives 12(1+ν)/5 instead of
48(1+ν)/5. The thesis's coefficient is the default (``THESIS_SHEAR_COEFFICIENT``); pass
``shear_coefficient=TIMOSHENKO_SHEAR_COEFFICIENT`` for the textbook one.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError, require_positive
from .compression import initial_modulus_fit
from .convert import specimen_displacement

THESIS_SHEAR_COEFFICIENT = 48.0 / 5.0
"""k in [1 + k(1+ν)(h/L)²], thesis Eq. 5 / Appendix A [1]."""

TIMOSHENKO_SHEAR_COEFFICIENT = 12.0 / 5.0
"""k from the textbook shear energy 6/5·V²/(2GA) with V = P/2 [1]."""

_SOURCE = "aerowarp.lab.flexure"


def _poisson(nu: float) -> float:
    if not (np.isfinite(nu) and -1.0 < nu <= 0.5):
        raise InputError(_SOURCE, "poisson_ratio", f"must lie in (-1, 0.5], got {nu!r}",
                         "give the Poisson ratio (the thesis measured 0.18, §6.1)")
    return float(nu)


def second_moment_rectangle(width_m: float, thickness_m: float) -> float:
    """Area moment of inertia I = b h³ / 12 [m⁴] of a rectangle (bending about the width axis)."""
    return require_positive(width_m, "width_m", _SOURCE) * require_positive(thickness_m, "thickness_m", _SOURCE) ** 3 / 12.0


def shear_correction(thickness_m: float, span_m: float, poisson_ratio: float,
                     shear_coefficient: float = THESIS_SHEAR_COEFFICIENT) -> float:
    """The bracket [1 + k(1+ν)(h/L)²] of Eq. 5 [1]: total over bending-only load-point deflection."""
    ratio = require_positive(thickness_m, "thickness_m", _SOURCE) / require_positive(span_m, "span_m", _SOURCE)
    return 1.0 + shear_coefficient * (1.0 + _poisson(poisson_ratio)) * ratio ** 2


def flexural_stress(load_n, span_m: float, width_m: float, thickness_m: float) -> np.ndarray:
    """Bottom-fibre stress at mid-span [Pa]: σ = M c / I with M = P L / 4, c = h / 2, i.e. 3PL/(2bh²)."""
    moment = np.asarray(load_n, dtype=float) * require_positive(span_m, "span_m", _SOURCE) / 4.0
    c = require_positive(thickness_m, "thickness_m", _SOURCE) / 2.0
    return moment * c / second_moment_rectangle(width_m, thickness_m)


def flexural_modulus_eq5(load_n, deflection_m, span_m: float, width_m: float, thickness_m: float,
                         poisson_ratio: float, shear_coefficient: float = THESIS_SHEAR_COEFFICIENT):
    """Young's modulus [Pa] from load P [N] and load-point deflection Δ [m], thesis Eq. 5 (Appendix A).

    E = P L³ / (48 I Δ) · [1 + k(1+ν)(h/L)²]. Works element-wise on arrays (a secant modulus per point).
    """
    p = np.asarray(load_n, dtype=float)
    delta = np.asarray(deflection_m, dtype=float)
    i = second_moment_rectangle(width_m, thickness_m)
    span = require_positive(span_m, "span_m", _SOURCE)
    with np.errstate(divide="ignore", invalid="ignore"):
        e = p * span ** 3 / (48.0 * i * delta)
    e = e * shear_correction(thickness_m, span_m, poisson_ratio, shear_coefficient)
    return float(e) if np.ndim(e) == 0 else e


def bending_strain(deflection_m, span_m: float, thickness_m: float, poisson_ratio: float,
                   shear_coefficient: float = THESIS_SHEAR_COEFFICIENT) -> np.ndarray:
    """Bottom-fibre bending strain at mid-span [1] from the load-point deflection Δ [m].

    Only the bending part of Δ strains the fibre: Δ_b = Δ / [1 + k(1+ν)(h/L)²], and for a central load
    ε = 6 h Δ_b / L². Hence σ/ε equals Eq. 5's E exactly.
    """
    delta = np.asarray(deflection_m, dtype=float)
    span = require_positive(span_m, "span_m", _SOURCE)
    h = require_positive(thickness_m, "thickness_m", _SOURCE)
    return 6.0 * h * delta / (span ** 2 * shear_correction(h, span, poisson_ratio, shear_coefficient))


def flexure_stress_strain(deflection_m, load_n, span_m: float, width_m: float, thickness_m: float,
                          poisson_ratio: float, machine_compliance_m_per_n: float = 0.0,
                          shear_coefficient: float = THESIS_SHEAR_COEFFICIENT):
    """(bottom-fibre strain [1], bottom-fibre stress [Pa]) of a three-point bending record.

    The crosshead deflection [m] is first corrected by the machine compliance [m/N] × load [N].
    """
    delta = specimen_displacement(deflection_m, load_n, machine_compliance_m_per_n)
    return (bending_strain(delta, span_m, thickness_m, poisson_ratio, shear_coefficient),
            flexural_stress(load_n, span_m, width_m, thickness_m))


def flexural_modulus_from_curve(strain, stress_pa, max_strain: float | None = None) -> float:
    """Flexural modulus [Pa]: slope of the initial linear part of the bending stress–strain curve.

    On a curve from :func:`flexure_stress_strain` this is Eq. 5 with P/Δ taken as the slope of the
    load–deflection record. ``max_strain=None`` detects the linear part automatically.
    """
    return initial_modulus_fit(strain, stress_pa, max_strain).modulus_pa


def flexural_strength(stress_pa) -> float:
    """Flexural strength [Pa]: the largest bottom-fibre stress of the record."""
    sig = np.asarray(stress_pa, dtype=float)
    if sig.size == 0 or not np.all(np.isfinite(sig)):
        raise InputError(_SOURCE, "stress_pa", "is empty or contains NaN", "pass a finite, non-empty curve")
    return float(sig.max())
