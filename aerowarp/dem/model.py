"""The Model: everything that does not change during a run (micro-parameters, masses, bond radii, dt)."""

from __future__ import annotations

import dataclasses

import numpy as np
from ..warp_setup import wp

from .kernels import BOND_CONTACT, BOND_NONE, BOND_PARALLEL, LawParams
from .params import Material
from .specimen import Specimen
from .timestep import ball_stiffness, critical_steps, scale_masses


_BOND_CODES = {"none": BOND_NONE, "parallel": BOND_PARALLEL, "contact": BOND_CONTACT}


def _series(a: float, b: float) -> float:
    return a * b / (a + b) if a + b > 0 else 0.0


@dataclasses.dataclass(frozen=True)
class Model:
    """Immutable micro-parameters on a device.

    ``params`` holds the law scalars (``kernels.LawParams``); ``radius``, ``mass``, ``inv_mass``,
    ``inertia``, ``inv_inertia`` are per-ball device arrays [m, kg, 1/kg, kg m^2, 1/(kg m^2)];
    ``bond_radius`` (B,) [m] the parallel-bond radii; ``dt`` [s] the time step.
    """

    material: Material
    specimen: Specimen
    device: str
    params: LawParams
    dt: float
    critical_dt: float
    mass_np: np.ndarray
    inertia_np: np.ndarray
    bond_radius_np: np.ndarray
    radius: wp.array
    mass: wp.array
    inv_mass: wp.array
    inertia: wp.array
    inv_inertia: wp.array
    skin_m: float

    @property
    def n(self) -> int:
        return self.specimen.n

    @classmethod
    def build(cls, specimen: Specimen, material: Material, device=None, force_effects: bool = False) -> "Model":
        """Build the model. ``force_effects`` evaluates every optional law term even at its null value
        (for the tests that show a null value changes nothing)."""
        device = str(wp.get_device(device))
        m = material
        radii = specimen.radii
        mass = m.density_kg_m3 * m.density_scale * 4.0 / 3.0 * np.pi * radii ** 3
        inertia = 0.4 * mass * radii ** 2                    # solid sphere: 2/5 m R^2
        bond_radius = m.bond_radius(radii[specimen.bonds[:, 0]], radii[specimen.bonds[:, 1]]) if specimen.bonds.size else np.zeros(0)
        kn = _series(m.kn_n_per_m, m.kn_n_per_m)
        ks = _series(m.ks_n_per_m, m.ks_n_per_m)
        kn_bar = m.bond_kn_pa_per_m * m.bond_stiffness_scale
        ks_bar = m.bond_ks_pa_per_m * m.bond_stiffness_scale
        wall_kn = _series(m.kn_n_per_m, m.wall_kn_n_per_m)
        wall_ks = _series(m.ks_n_per_m, m.wall_ks_n_per_m)
        stiffening_bound = 1.0 + m.contact_stiffening          # Kn_eff at an overlap of R_A+R_B
        k_tran, k_rot = ball_stiffness(radii, specimen.bonds, bond_radius, kn * stiffening_bound, ks, kn_bar, ks_bar,
                                       wall_kn, m.bond_model)
        if m.mass_scaling:
            mass, inertia = scale_masses(mass, inertia, k_tran, k_rot)
        critical = float(np.min(critical_steps(mass, inertia, k_tran, k_rot)))
        dt = float(m.timestep_s) if m.timestep_s is not None else m.dt_safety * critical
        p = LawParams()
        p.dt = dt
        p.kn = kn
        p.ks = ks
        p.friction = m.friction
        p.stiffening = m.contact_stiffening
        p.rolling = m.rolling_resistance
        p.rolling_on = int(force_effects or m.rolling_resistance != 0.0)
        p.bond_model = _BOND_CODES[m.bond_model]
        p.kn_bar = kn_bar
        p.ks_bar = ks_bar
        p.sigma_c = m.bond_tensile_strength_pa * m.bond_strength_scale
        p.tau_c = m.bond_shear_strength_pa * m.bond_strength_scale
        p.yield_ratio = m.bond_yield_ratio
        p.yield_on = int(force_effects or m.bond_yield_ratio != 1.0)
        p.cb_normal = m.contact_bond_normal_strength_n * m.bond_strength_scale
        p.cb_shear = m.contact_bond_shear_strength_n * m.bond_strength_scale
        p.wall_kn = wall_kn
        p.wall_ks = wall_ks
        p.wall_friction = m.wall_friction
        p.damping = m.damping
        p.box = wp.vec3d(*[float(b) for b in specimen.box])
        p.periodic_xy = int(specimen.periodic_xy)
        p.h0 = specimen.height_m
        skin = m.verlet_skin_ratio * float(np.mean(radii))
        p.half_skin = 0.5 * skin

        def arr(values):
            return wp.array(np.asarray(values, np.float64), dtype=wp.float64, device=device)

        return cls(material=m, specimen=specimen, device=device, params=p, dt=dt, critical_dt=critical,
                   mass_np=mass, inertia_np=inertia, bond_radius_np=np.asarray(bond_radius, np.float64),
                   radius=arr(radii), mass=arr(mass), inv_mass=arr(1.0 / mass), inertia=arr(inertia),
                   inv_inertia=arr(1.0 / inertia), skin_m=skin)
