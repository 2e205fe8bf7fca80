"""Conversion of raw machine records (displacement [m], load [N]) to engineering strain and stress.

Thesis §4.1: "The load-displacement curves were converted to stress-strain curves by dividing the loads
by the original cross-sectional areas of the specimen, and the displacements by the original height",
after correcting the displacement for the machine compliance.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError, require_positive

STANDARD_GRAVITY_M_S2 = 9.80665
"""Standard gravity [m/s²]: one kilogram-force is this many newtons (thesis Table 5 loads in kg)."""

_SOURCE = "aerowarp.lab.convert"


def circle_area(diameter_m: float) -> float:
    """Cross-sectional area [m²] of a cylinder of diameter ``diameter_m`` [m]: π d² / 4."""
    return float(np.pi * require_positive(diameter_m, "diameter_m", _SOURCE) ** 2 / 4.0)


def specimen_displacement(displacement_m, load_n, machine_compliance_m_per_n: float = 0.0) -> np.ndarray:
    """Displacement of the specimen itself [m]: crosshead displacement minus compliance [m/N] × load [N].

    The machine (frame, load cell, fixtures) deflects in series with the specimen, so the crosshead
    reading overstates the specimen's deformation by ``C·P``.
    """
    if not (np.isfinite(machine_compliance_m_per_n) and machine_compliance_m_per_n >= 0):
        raise InputError(_SOURCE, "machine_compliance_m_per_n",
                         f"must be a finite number >= 0, got {machine_compliance_m_per_n!r}",
                         "give the machine compliance in m/N (0 if already corrected)")
    d = np.asarray(displacement_m, dtype=float)
    p = np.asarray(load_n, dtype=float)
    return d - machine_compliance_m_per_n * p


def compression_stress_strain(displacement_m, load_n, height_m: float, area_m2: float,
                              machine_compliance_m_per_n: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Engineering (strain [1], stress [Pa]) of a compression test, compression positive.

    strain = (d − C·P) / h0,  stress = P / A0  (thesis §4.1).
    """
    h = require_positive(height_m, "height_m", _SOURCE)
    a = require_positive(area_m2, "area_m2", _SOURCE)
    d = specimen_displacement(displacement_m, load_n, machine_compliance_m_per_n)
    return d / h, np.asarray(load_n, dtype=float) / a
