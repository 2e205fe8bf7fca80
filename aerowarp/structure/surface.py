"""Specific surface area of a sphere packing, the simulated counterpart of a BET measurement (thesis Table 4).

A gas molecule of radius ``probe_radius_m`` (nitrogen in BET: kinetic diameter 0.364 nm) reaches a
point of a particle's surface when its centre, at distance R + r_p from the particle's centre, lies
outside every other particle inflated by r_p (the Lee-Richards accessible surface; computed by
Shrake-Rupley point sampling). Per particle, the accessible fraction of the sampled points times
4 pi R^2 is its accessible area; divided by the particles' mass (at the skeletal density) this is the
specific surface area [m^2/kg]. Necks between touching particles and the crevices of a compacted
packing are where the area is lost; rigid spheres lose it only by coming closer, not by fusing.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from .graph import periodic_axes, periodic_tree

NITROGEN_PROBE_RADIUS_M = 0.182e-9
"""Half the kinetic diameter of N2 (0.364 nm), the adsorbate of a BET measurement [m]."""
SILICA_DENSITY_KG_M3 = 2200.0
"""Skeletal density of amorphous silica [kg/m^3], the default density of the particles' own solid."""


def sphere_points(count: int) -> np.ndarray:
    """``count`` nearly uniform unit vectors (count, 3) on the Fibonacci (golden-angle) spiral."""
    k = np.arange(count) + 0.5
    z = 1.0 - 2.0 * k / count
    ring = np.sqrt(1.0 - z * z)
    azimuth = math.pi * (1.0 + math.sqrt(5.0)) * k
    return np.stack([ring * np.cos(azimuth), ring * np.sin(azimuth), z], axis=1)


def accessible_fractions(positions, radii, probe_radius_m: float, box=None, periodic=(False, False, False),
                         points_per_sphere: int = 48) -> np.ndarray:
    """Per particle, the fraction [1] of its surface a probe of radius ``probe_radius_m`` [m] can touch.

    ``positions`` (N, 3) [m], ``radii`` (N,) [m]; along the ``periodic`` axes of ``box`` [m] the minimum
    image is used. Each particle's surface is sampled at ``points_per_sphere`` points (the error of a
    fraction is about 1/points_per_sphere per buried cap edge).
    """
    positions = np.asarray(positions, np.float64).reshape(-1, 3)
    radii = np.asarray(radii, np.float64)
    if probe_radius_m < 0 or points_per_sphere < 1:
        raise InputError("accessible_fractions", "probe_radius_m" if probe_radius_m < 0 else "points_per_sphere",
                         "must be >= 0 (probe) and >= 1 (points)", "give a probe radius >= 0 m and at least one point")
    n = radii.size
    if n == 0:
        return np.zeros(0)
    reach = radii + probe_radius_m
    axes = np.array(periodic_axes(periodic))
    if axes.any() and box is None:
        raise InputError("accessible_fractions", "box", "is needed along a periodic axis", "give the box [m]")
    box = np.ones(3) if box is None else np.asarray(box, np.float64)
    tree = periodic_tree(positions, box, axes)
    near = tree.sparse_distance_matrix(tree, 2.0 * float(reach.max()), output_type="ndarray")
    overlapping = (near["i"] != near["j"]) & (near["v"] < reach[near["i"]] + reach[near["j"]])
    owner, other = near["i"][overlapping], near["j"][overlapping]
    offset = positions[other] - positions[owner]
    offset[:, axes] -= box[axes] * np.round(offset[:, axes] / box[axes])    # minimum image
    points = sphere_points(points_per_sphere)
    # a point r_i u of the owner's inflated sphere is buried when it lies inside the other's: |r_i u - d| < r_j
    gap = reach[owner, None, None] * points[None] - offset[:, None, :]
    inside = np.einsum("pkx,pkx->pk", gap, gap) < reach[other, None] ** 2
    buried = np.zeros((n, points_per_sphere), bool)
    np.logical_or.at(buried, owner, inside)
    return 1.0 - buried.mean(axis=1)


def specific_surface_area(positions, radii, skeletal_density_kg_m3: float, probe_radius_m: float = NITROGEN_PROBE_RADIUS_M,
                          box=None, periodic=(False, False, False), points_per_sphere: int = 48) -> float:
    """Specific surface area [m^2/kg]: sum_i f_i 4 pi R_i^2 / sum_i rho_s 4/3 pi R_i^3, f_i from
    :func:`accessible_fractions`; ``skeletal_density_kg_m3`` [kg/m^3] is the particles' own density."""
    fractions = accessible_fractions(positions, radii, probe_radius_m, box, periodic, points_per_sphere)
    return area_per_mass(fractions, radii, skeletal_density_kg_m3)


def area_per_mass(fractions, radii, skeletal_density_kg_m3: float) -> float:
    """sum_i f_i 4 pi R_i^2 / sum_i rho_s 4/3 pi R_i^3 [m^2/kg] from the accessible fractions f_i [1] and radii [m]."""
    radii = np.asarray(radii, np.float64)
    if radii.size == 0:
        return math.nan
    area = float(np.sum(np.asarray(fractions) * 4.0 * math.pi * radii ** 2))
    return area / (skeletal_density_kg_m3 * 4.0 / 3.0 * math.pi * float(np.sum(radii ** 3)))
