"""Structure analysis: porosity, radial distribution, coordination, dead ends and fractal dimension.

Every function takes SI arrays (positions and radii in metres, the box spanning 0..box [m]) and a
periodicity per axis; :func:`analyze_structure` collects them into one JSON-ready dict, which is what
``aerowarp structure`` and ``aerowarp analyze`` print.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError
from . import fractal
from .graph import (clusters, contact_gap_fraction, dead_ends, pair_distances, periodic_axes, periodic_tree,
                    structure_contacts, unique_pairs)
from .structure import Structure
from .surface import NITROGEN_PROBE_RADIUS_M, SILICA_DENSITY_KG_M3, accessible_fractions, area_per_mass


def lens_volume(r1, r2, d):
    """Volume [m^3] of the intersection of two spheres of radii r1, r2 [m] whose centres are d [m] apart.

    Two-sphere lens: V = pi (r1 + r2 - d)^2 (d^2 + 2 d r1 - 3 r1^2 + 2 d r2 + 6 r1 r2 - 3 r2^2) / (12 d)
    for |r1 - r2| < d < r1 + r2; the smaller sphere's volume when one holds the other; 0 when apart.
    """
    r1, r2, d = np.broadcast_arrays(np.asarray(r1, np.float64), np.asarray(r2, np.float64), np.asarray(d, np.float64))
    small = np.minimum(r1, r2)
    inside = d <= np.abs(r1 - r2)
    apart = d >= r1 + r2
    safe_d = np.where(inside | apart, 1.0, d)
    lens = math.pi * (r1 + r2 - safe_d) ** 2 * (safe_d ** 2 + 2 * safe_d * r1 - 3 * r1 ** 2 + 2 * safe_d * r2
                                                + 6 * r1 * r2 - 3 * r2 ** 2) / (12 * safe_d)
    return np.where(apart, 0.0, np.where(inside, 4.0 / 3.0 * math.pi * small ** 3, lens))


def solid_volume(positions, radii, box, periodic=(True, True, True)) -> float:
    """Volume [m^3] covered by the spheres: sum of sphere volumes minus every pairwise lens overlap.

    Inclusion-exclusion stopped at pairs: exact when no point lies inside three or more spheres
    (true for touching or slightly overlapping aggregates; a triple overlap would be subtracted
    twice). Overlaps through a periodic face use the minimum image; a sphere must not overlap its own
    image (periodic edges > 2 r_max), and along a free axis the spheres are taken to lie inside 0..box.
    """
    radii = np.asarray(radii, np.float64)
    spheres = 4.0 / 3.0 * math.pi * np.sum(radii ** 3)
    if radii.size < 2:
        return float(spheres)
    pairs, d = pair_distances(positions, box, periodic, 2.0 * radii.max())
    overlap = lens_volume(radii[pairs[:, 0]], radii[pairs[:, 1]], d).sum() if d.size else 0.0
    return float(spheres - overlap)


def porosity(positions, radii, box, periodic=(True, True, True)) -> float:
    """Porosity [1]: 1 - (volume covered by the spheres, :func:`solid_volume`) / (box volume)."""
    return 1.0 - solid_volume(positions, radii, box, periodic) / float(np.prod(np.asarray(box, np.float64)))


def radial_distribution(positions, box, r_max_m: float, bins: int, periodic=True) -> tuple[np.ndarray, np.ndarray]:
    """Radial distribution function g(r) [1] at the bin centres r [m], from 0 to ``r_max_m`` [m] in ``bins`` bins.

    g(r) = n(r) / (N_c rho 4/3 pi (r_k+1^3 - r_k^3)), with n(r) the pairs in the shell, rho = (N-1)/V
    (so that g -> 1 for uniform random points) and N_c the centres used. Along a periodic axis every
    particle is a centre (minimum image; ``r_max_m`` must not exceed half that box edge); along a free
    axis only the particles at least ``r_max_m`` from both faces are centres (guard zone, no edge bias).
    """
    positions = np.asarray(positions, np.float64).reshape(-1, 3)
    box = np.asarray(box, np.float64)
    axes = np.array(periodic_axes(periodic))
    if bins < 1 or not r_max_m > 0:
        raise InputError("radial_distribution", "bins" if bins < 1 else "r_max_m", "must be positive",
                         "give bins >= 1 and r_max_m > 0 m")
    if axes.any() and r_max_m > 0.5 * box[axes].min() * (1 + 1e-12):
        raise InputError("radial_distribution", "r_max_m", f"{r_max_m:g} m exceeds half the smallest periodic box edge",
                         f"give r_max_m <= {0.5 * box[axes].min():g} m")
    inner = np.all((positions[:, ~axes] >= r_max_m) & (positions[:, ~axes] <= box[~axes] - r_max_m), axis=1)
    n_centres = int(inner.sum())
    if n_centres == 0 or positions.shape[0] < 2:
        raise InputError("radial_distribution", "r_max_m", "leaves no particle far enough from the free faces",
                         "give a smaller r_max_m, or more particles")
    edges = np.linspace(0.0, r_max_m, bins + 1)
    tree = periodic_tree(positions, box, axes)
    centres = periodic_tree(positions[inner], box, axes)
    counts = centres.count_neighbors(tree, edges, cumulative=False)[1:]
    density = (positions.shape[0] - 1) / float(np.prod(box))
    shell = 4.0 / 3.0 * math.pi * np.diff(edges ** 3)
    return 0.5 * (edges[1:] + edges[:-1]), counts / (n_centres * density * shell)


def coordination(n: int, edges) -> tuple[np.ndarray, dict[int, int], float]:
    """Contacts per particle (N,) [1], the histogram {contacts: particles} and the mean coordination 2M/N [1]."""
    edges = unique_pairs(edges)
    counts = np.bincount(edges.ravel(), minlength=n).astype(np.int64) if n else np.zeros(0, np.int64)
    values, number = np.unique(counts, return_counts=True)
    histogram = {int(v): int(c) for v, c in zip(values, number)}
    return counts, histogram, float(counts.mean()) if n else 0.0


CORRELATION_FIT_RANGE = (4.0, 16.0)  # in units of the mean radius


def _fit_dict(fit: fractal.FractalFit, fit_range_m: tuple[float, float]) -> dict:
    return {"dimension": float(fit.dimension), "prefactor": float(fit.prefactor), "estimator": fit.estimator,
            "fit_range": [float(x) for x in fit.fit_range], "fit_range_unit": fit.fit_range_unit,
            "fit_range_m": [float(x) for x in fit_range_m], "points": int(fit.points)}


def _gyration(structure: Structure, radius_mean: float) -> dict:
    """The mass-radius fit over the merge history; ``fit_range_m`` is the Rg span [m] of the clusters it used."""
    history = np.asarray(structure.merge_history, np.float64).reshape(-1, 2)
    try:
        fit = fractal.gyration_dimension(history, radius_mean)
    except InputError as error:
        return {"dimension": None, "estimator": "gyration (mass-radius)", "reason": error.problem}
    low, high = fit.fit_range
    used = history[(history[:, 0] >= low) & (history[:, 0] <= high), 1]
    return _fit_dict(fit, (used.min(), used.max()))


def fractal_dimensions(structure: Structure) -> dict:
    """The gyration estimate (from ``merge_history``, when the file has one) and the correlation estimate.

    The correlation fit spans [4 r_mean, 16 r_mean], its top clipped to half the smallest box edge
    (the minimum-image limit); ``clipped_to_half_box`` says whether that happened. Each entry states its
    ``estimator`` and ``fit_range_m`` [m] (for the gyration fit: the Rg span of the clusters used).
    """
    radius_mean = float(np.mean(structure.radii))
    out: dict = {}
    if structure.merge_history is not None and len(structure.merge_history):
        out["gyration"] = _gyration(structure, radius_mean)
    else:
        out["gyration"] = {"dimension": None, "estimator": "gyration (mass-radius)", "reason": "the file has no merge_history"}
    low, high = CORRELATION_FIT_RANGE[0] * radius_mean, CORRELATION_FIT_RANGE[1] * radius_mean
    limit = 0.5 * float(np.min(structure.box))
    clipped = high > limit
    high = min(high, limit)
    if high <= low:
        out["correlation"] = {"dimension": None, "estimator": "correlation integral", "fit_range_m": [low, high],
                              "reason": "the box is too small for a fit over [4 r_mean, 16 r_mean]"}
    else:
        try:
            fit = _fit_dict(fractal.correlation_dimension(structure.positions, structure.radii, structure.box,
                                                          low, high, periodic=all(structure.periodic)), (low, high))
        except InputError as error:
            fit = {"dimension": None, "estimator": "correlation integral", "fit_range_m": [low, high],
                   "reason": error.problem}
        fit["clipped_to_half_box"] = bool(clipped)
        out["correlation"] = fit
    return out


def _first_peak(structure: Structure) -> float | None:
    """Position [m] of the first (contact-shell) peak of g(r): the highest bin at r <= 2.02 r_max.

    Bins are r_mean/10 wide; r_max is the largest radius, so the range holds every touching pair
    (gap <= 1 %) and none of the second shell of a dense packing. Free axes use a guard zone
    (:func:`radial_distribution`), so a small free box may leave no centre: then None.
    """
    radius_mean = float(np.mean(structure.radii))
    axes = np.array(periodic_axes(structure.periodic))
    box = np.asarray(structure.box, np.float64)
    r_max = 2.02 * float(np.max(structure.radii))
    r_max = min(r_max, 0.5 * box[axes].min()) if axes.any() else min(r_max, 0.25 * box.min())
    bins = max(int(math.ceil(r_max / (0.1 * radius_mean))), 1)
    try:
        r, g = radial_distribution(structure.positions, structure.box, r_max, bins, structure.periodic)
    except InputError:
        return None
    return float(r[int(np.argmax(g))]) if np.any(g > 0) else None


def n2_surface(structure: Structure) -> dict:
    """The surface a N2 molecule can touch (:mod:`.surface`): its fraction [1] of the particles' total surface,
    and per kg [m^2/kg] for particles of silica's skeletal density."""
    if structure.n == 0:
        return {"n2_accessible_surface_fraction": None, "specific_surface_area_silica_m2_per_kg": None}
    radii = np.asarray(structure.radii, np.float64)
    fractions = accessible_fractions(structure.positions, radii, NITROGEN_PROBE_RADIUS_M, structure.box, structure.periodic)
    return {"n2_accessible_surface_fraction": float(np.sum(fractions * radii ** 2) / np.sum(radii ** 2)),
            "specific_surface_area_silica_m2_per_kg": area_per_mass(fractions, radii, SILICA_DENSITY_KG_M3)}


def analyze_structure(structure: Structure, gap_fraction: float | None = None) -> dict:
    """The JSON-ready analysis of a structure: porosity, coordination, dead ends, clusters, g(r), fractal dimension,
    the surface a N2 molecule reaches (fraction, and m^2/kg for particles of silica's density).

    Contacts are the file's ``contacts``; when it has none (or ``gap_fraction`` [1] is given) they are
    the pairs with centre distance <= r_i + r_j + gap_fraction min(r_i, r_j) (default gap fraction: the
    generator's, else 0.01), found through the periodic faces where the structure is periodic.
    """
    n = structure.n
    contacts = structure_contacts(structure, gap_fraction)
    contacts_source = ("file" if structure.contacts is not None and gap_fraction is None else
                       f"found: centre distance <= r_i + r_j + {contact_gap_fraction(structure, gap_fraction):g} min(r_i, r_j)")
    phi_pore = porosity(structure.positions, structure.radii, structure.box, structure.periodic)
    _, histogram, mean_coordination = coordination(n, contacts)
    found = dead_ends(n, contacts)
    components = clusters(n, contacts)
    notes = []
    free = ~np.array(periodic_axes(structure.periodic))
    if free.any():
        p, r, box = np.asarray(structure.positions), np.asarray(structure.radii)[:, None], np.asarray(structure.box)
        crossing = int(np.sum(np.any((p[:, free] - r < 0) | (p[:, free] + r > box[free]), axis=1)))
        if crossing:
            notes.append(f"{crossing} spheres cross a free face of the box; the porosity counts their whole volume")
    return {
        "n": n,
        "box_m": [float(x) for x in structure.box],
        "periodic": [bool(p) for p in structure.periodic],
        "radius_mean_m": float(np.mean(structure.radii)) if n else None,
        "radius_std_m": float(np.std(structure.radii)) if n else None,
        "porosity": phi_pore,
        "volume_fraction": 1.0 - phi_pore,
        "fractal_dimension": fractal_dimensions(structure) if n else {},
        "contacts": int(len(contacts)),
        "contacts_source": contacts_source,
        "mean_coordination": mean_coordination,
        "coordination_histogram": {str(k): v for k, v in histogram.items()},
        "dead_end_fraction": found.fraction(found.outside_backbone),
        "dangling_fraction": found.fraction(found.dangling),
        "dead_ends": found.summary(),
        "clusters": len(components),
        "largest_cluster": len(components[0]) if components else 0,
        "largest_cluster_fraction": len(components[0]) / n if n else 0.0,
        "g_r_first_peak_m": _first_peak(structure) if n > 1 else None,
        **n2_surface(structure),
        "notes": notes,
    }
