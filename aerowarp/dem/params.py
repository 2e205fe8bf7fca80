"""The ``[material]`` section: PFC micro-parameters of balls, bonds and platens (thesis Table 7), SI units.

Every optional law term has a null value at which it changes nothing (``rolling_resistance = 0``,
``bond_yield_ratio = 1``, ``contact_stiffening = 0``, ``bond_stiffness_scale = 1``,
``bond_strength_scale = 1``, ``density_scale = 1``); the effect plug-ins map test conditions to them.
"""

from __future__ import annotations

import dataclasses
import math

from ..config import param
from ..errors import InputError
from ..structure.surface import SILICA_DENSITY_KG_M3

BOND_MODELS = ("parallel", "contact", "none")


@dataclasses.dataclass(frozen=True)
class Material:
    """Ball, bond and platen micro-parameters (PFC3D linear contact + parallel bond, Table 7)."""

    # balls (linear contact model; ball stiffnesses combine in series at a contact)
    density_kg_m3: float = param(480.0, unit="kg/m^3", doc="ball density (Table 7: the aerogel's bulk density)", gt=0.0)
    skeletal_density_kg_m3: float = param(SILICA_DENSITY_KG_M3, unit="kg/m^3", doc="density of the particles' own solid (amorphous silica "
                                          "~2200); only the specific surface area uses it, the ball masses use density_kg_m3", gt=0.0)
    kn_n_per_m: float = param(135.0, unit="N/m", doc="ball normal stiffness kn (contact: kn_A*kn_B/(kn_A+kn_B))", gt=0.0)
    ks_n_per_m: float = param(130.0, unit="N/m", doc="ball shear stiffness ks (in series like kn)", ge=0.0)
    friction: float = param(0.6, unit="1", doc="ball-ball Coulomb friction coefficient mu", ge=0.0)
    # bonds
    bond_model: str = param("parallel", unit="-", doc="parallel bond (force + moment), contact bond (force only) or none",
                            choices=BOND_MODELS)
    bond_distance_factor: float = param(1.05, unit="1", doc="pairs with centre distance < factor*(R_A+R_B) are bonded", ge=1.0)
    bond_kn_pa_per_m: float = param(1.82e15, unit="Pa/m", doc="parallel-bond normal stiffness per area kn_bar (Eq. 3)", ge=0.0)
    bond_ks_pa_per_m: float = param(1.82e15, unit="Pa/m", doc="parallel-bond shear stiffness per area ks_bar", ge=0.0)
    bond_radius_m: float | None = param(None, unit="m", doc="absolute parallel-bond radius R_bar (Table 7 'Radii')", gt=0.0)
    bond_radius_ratio: float | None = param(None, unit="1", doc="relative bond radius lambda_bar: R_bar = lambda_bar*min(R_A,R_B) (default 1)", gt=0.0)
    bond_tensile_strength_pa: float = param(190e6, unit="Pa", doc="parallel-bond normal strength sigma_c (Eq. 4)", gt=0.0)
    bond_shear_strength_pa: float = param(190e6, unit="Pa", doc="parallel-bond shear strength tau_c (Eq. 4)", gt=0.0)
    contact_bond_normal_strength_n: float = param(1.07e-8, unit="N", doc="contact-bond tensile strength (Eq. 2: 190 MPa*4R^2)", gt=0.0)
    contact_bond_shear_strength_n: float = param(1.07e-8, unit="N", doc="contact-bond shear strength", gt=0.0)
    # platens
    wall_kn_n_per_m: float = param(1.0e10, unit="N/m", doc="platen normal stiffness (in series with the ball's kn)", gt=0.0)
    wall_ks_n_per_m: float = param(1.0e10, unit="N/m", doc="platen shear stiffness (in series with the ball's ks)", ge=0.0)
    wall_friction: float = param(0.6, unit="1", doc="ball-platen friction coefficient", ge=0.0)
    # integration
    damping: float = param(0.7, unit="1", doc="Cundall local damping alpha: F_d = -alpha*|F|*sign(v) per component", ge=0.0, lt=1.0)
    dt_safety: float = param(0.5, unit="1", doc="time step = dt_safety * min critical step sqrt(m/k), sqrt(I/k_rot)", gt=0.0, le=1.0)
    timestep_s: float | None = param(None, unit="s", doc="fixed time step instead of the automatic one", gt=0.0)
    density_scale: float = param(1.0, unit="1", doc="uniform density (mass and inertia) multiplier for quasi-static runs; null 1", gt=0.0)
    mass_scaling: bool = param(False, unit="-", doc="PFC-style per-particle density scaling: raise light balls' mass so every "
                               "ball's critical step reaches the median one")
    verlet_skin_ratio: float = param(0.4, unit="1", doc="Verlet skin / mean radius; the list is rebuilt after a move of half the skin", gt=0.0)
    # effects (null values change nothing)
    rolling_resistance: float = param(0.0, unit="1", doc="PFC rolling-resistance coefficient mu_r (rrlinear); null 0", ge=0.0)
    bond_yield_ratio: float = param(1.0, unit="1", doc="bond plasticity: stresses above this fraction of the strength are capped "
                                    "and become permanent set, and the bond breaks once it has deformed as far as a brittle "
                                    "one does at its strength; null 1 (breaks before it yields)", gt=0.0, le=1.0)
    contact_stiffening: float = param(0.0, unit="1", doc="densification: Kn_eff = Kn*(1 + c*overlap/(R_A+R_B)); null 0", ge=0.0)
    bond_stiffness_scale: float = param(1.0, unit="1", doc="multiplier on kn_bar, ks_bar (rate/temperature effects); null 1", gt=0.0)
    bond_strength_scale: float = param(1.0, unit="1", doc="multiplier on bond strengths (rate/temperature effects); null 1", gt=0.0)

    def validate(self, source: str, prefix: str) -> None:
        if self.bond_radius_m is not None and self.bond_radius_ratio is not None:
            raise InputError(source, prefix + "bond_radius_m", "is given together with bond_radius_ratio",
                             "give either an absolute bond radius or a ratio lambda_bar, not both")
        for name in ("kn_n_per_m", "bond_kn_pa_per_m", "wall_kn_n_per_m"):
            if not math.isfinite(getattr(self, name)):
                raise InputError(source, prefix + name, "is not finite", "give a finite stiffness")

    def bond_radius(self, radius_a_m, radius_b_m):
        """Parallel-bond radius R_bar [m]: absolute, or lambda_bar*min(R_A, R_B) (PFC); arrays accepted."""
        import numpy as np

        smaller = np.minimum(radius_a_m, radius_b_m)
        if self.bond_radius_m is not None:
            return np.full_like(np.asarray(smaller, dtype=np.float64), self.bond_radius_m)
        ratio = 1.0 if self.bond_radius_ratio is None else self.bond_radius_ratio
        return ratio * np.asarray(smaller, dtype=np.float64)
