"""First estimates of the micro-parameters from measured macro-properties (thesis §5.3.6-5.3.7).

These are the relations PFC3D gives for a simple cubic array of equal spheres, each bond or contact
compared to an elastic beam between particle centres. They are the starting point of the calibration
(thesis Fig. 14), not its result: a DLCA network is far from a cubic array. SI units throughout.
"""

from __future__ import annotations

import dataclasses

from ..errors import require_positive

_SOURCE = "aerowarp.fit.estimates"


def ball_stiffness_from_modulus(modulus_pa: float, radius_m: float) -> float:
    """Ball normal stiffness kn [N/m] = 4·R·E (thesis Eq. 1, E = Kn / 4R).

    ``modulus_pa``: the assembly's Young's modulus E [Pa]; ``radius_m``: the particle radius R [m].
    Thesis §6.3: E = 128 MPa, R = 35 nm give 17.9 N/m ("18 N/m").
    """
    return 4.0 * require_positive(radius_m, "radius_m", _SOURCE) * require_positive(modulus_pa, "modulus_pa", _SOURCE)


def bond_normal_strength_from_tensile(tensile_strength_pa: float, radius_m: float) -> float:
    """Contact-bond normal strength Sn [N] = 4·R²·σt (thesis Eq. 2, σt = Sn / 4R²).

    ``tensile_strength_pa``: the assembly's tensile strength σt [Pa]; ``radius_m``: R [m].
    """
    return 4.0 * require_positive(radius_m, "radius_m", _SOURCE) ** 2 * require_positive(tensile_strength_pa, "tensile_strength_pa", _SOURCE)


def parallel_bond_stiffness_from_modulus(bond_modulus_pa: float, bond_length_m: float) -> float:
    """Parallel-bond normal stiffness per area k̄n [Pa/m] = E_p / L (thesis Eq. 3).

    ``bond_modulus_pa``: the bond material's modulus E_p [Pa] (the thesis takes the measured modulus);
    ``bond_length_m``: the bond length L [m] between the two centres (thesis: 70 nm, 1.83e15 Pa/m).
    """
    return require_positive(bond_modulus_pa, "bond_modulus_pa", _SOURCE) / require_positive(bond_length_m, "bond_length_m", _SOURCE)


def parallel_bond_strengths(strength_pa: float) -> tuple[float, float]:
    """Parallel-bond normal and shear strengths (σc, τc) [Pa] = (S, S) (thesis Eq. 4).

    ``strength_pa``: the measured compressive strength S [Pa] (thesis: 190 MPa).
    """
    s = require_positive(strength_pa, "strength_pa", _SOURCE)
    return s, s


@dataclasses.dataclass(frozen=True)
class Estimate:
    """One first estimate: the scene path it sets, its value [SI], and the equation it comes from."""

    path: str
    value: float
    unit: str
    source: str


def first_estimates(modulus_pa: float, strength_pa: float | None, radius_m: float,
                    tensile_strength_pa: float | None = None, bond_length_m: float | None = None) -> list[Estimate]:
    """The thesis's first estimates (Fig. 14, step 1) of the ``[material]`` parameters.

    kn from Eq. 1 (ks taken equal, §5.3.6); k̄n = k̄s from Eq. 3 with E_p = E and L = 2R unless given;
    σc = τc = S from Eq. 4 when a strength is given; the contact-bond strength Sn from Eq. 2 when a
    tensile strength is given.
    """
    length = bond_length_m if bond_length_m is not None else 2.0 * require_positive(radius_m, "radius_m", _SOURCE)
    kn = ball_stiffness_from_modulus(modulus_pa, radius_m)
    kbar = parallel_bond_stiffness_from_modulus(modulus_pa, length)
    rows = [
        Estimate("material.kn_n_per_m", kn, "N/m", f"Eq. 1: kn = 4 R E = 4 x {radius_m:.3g} m x {modulus_pa:.3g} Pa"),
        Estimate("material.ks_n_per_m", kn, "N/m", "§5.3.6: ks taken equal to kn"),
        Estimate("material.bond_kn_pa_per_m", kbar, "Pa/m", f"Eq. 3: kn_bar = E_p / L = {modulus_pa:.3g} Pa / {length:.3g} m"),
        Estimate("material.bond_ks_pa_per_m", kbar, "Pa/m", "§6.3: ks_bar taken equal to kn_bar"),
    ]
    if strength_pa is not None:
        sigma_c, tau_c = parallel_bond_strengths(strength_pa)
        rows += [Estimate("material.bond_tensile_strength_pa", sigma_c, "Pa", f"Eq. 4: sigma_c = S = {strength_pa:.3g} Pa"),
                 Estimate("material.bond_shear_strength_pa", tau_c, "Pa", f"Eq. 4: tau_c = S = {strength_pa:.3g} Pa")]
    if tensile_strength_pa is not None:
        sn = bond_normal_strength_from_tensile(tensile_strength_pa, radius_m)
        rows.append(Estimate("material.contact_bond_normal_strength_n", sn, "N",
                             f"Eq. 2: Sn = 4 R^2 sigma_t = 4 x ({radius_m:.3g} m)^2 x {tensile_strength_pa:.3g} Pa"))
    return rows
