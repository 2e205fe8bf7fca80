"""Automatic time step (PFC): dt = safety * min over balls of sqrt(m/k_tran) and sqrt(I/k_rot).

k_tran [N/m] sums, over a ball's bonds, the contact and bond normal stiffness (Kn + kn_bar*A) plus an
allowance of ``SPARE_CONTACTS`` unbonded contacts (Kn each) and one platen contact, because contacts
appear during the run; k_rot [N m/rad] sums (Ks + ks_bar*A)*R^2 + kn_bar*I + ks_bar*J per bond plus
the allowance's Ks*R^2. Mass scaling (PFC density scaling) raises the mass and inertia of the balls
whose critical step is below the median to bring them up to it.
"""

from __future__ import annotations

import numpy as np

SPARE_CONTACTS = 6


def ball_stiffness(radii, bonds, bond_radius, kn, ks, kn_bar, ks_bar, wall_kn, model: str = "parallel"):
    """Per-ball translational [N/m] and rotational [N m/rad] stiffness sums (see the module docstring)."""
    radii = np.asarray(radii, np.float64)
    n = radii.size
    bonds = np.asarray(bonds, np.int64).reshape(-1, 2)
    rbar = np.asarray(bond_radius, np.float64)
    area = np.pi * rbar ** 2
    inertia = area * rbar ** 2 / 4.0
    k_tran = np.full(n, SPARE_CONTACTS * max(kn, ks) + wall_kn)
    k_rot = SPARE_CONTACTS * ks * radii ** 2 + wall_kn * radii ** 2
    if bonds.size:
        parallel = model == "parallel"
        kt_bond = max(kn, ks) + (max(kn_bar, ks_bar) * area if parallel else 0.0)
        for side in (0, 1):
            i = bonds[:, side]
            np.add.at(k_tran, i, kt_bond)
            kr = (ks + (ks_bar * area if parallel else 0.0)) * radii[i] ** 2
            if parallel:
                kr = kr + kn_bar * inertia + ks_bar * 2.0 * inertia
            np.add.at(k_rot, i, kr)
    return k_tran, k_rot


def critical_steps(mass, inertia, k_tran, k_rot):
    """Per-ball critical step [s]: min(sqrt(m/k_tran), sqrt(I/k_rot))."""
    return np.minimum(np.sqrt(mass / k_tran), np.sqrt(inertia / k_rot))


def scale_masses(mass, inertia, k_tran, k_rot):
    """PFC-style density scaling: raise m and I of the balls below the median critical step to it."""
    target = float(np.median(critical_steps(mass, inertia, k_tran, k_rot)))
    return np.maximum(mass, k_tran * target ** 2), np.maximum(inertia, k_rot * target ** 2)
