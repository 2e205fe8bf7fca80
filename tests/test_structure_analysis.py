"""Porosity, g(r), coordination and the whole analysis, against analytic cases."""

import json
import math

import numpy as np
import pytest

from aerowarp.errors import InputError
from aerowarp.structure import Structure
from aerowarp.structure.analysis import (analyze_structure, coordination, lens_volume, porosity, radial_distribution,
                                         solid_volume)
from aerowarp.structure.graph import find_contacts

NM = 1.0e-9


def sphere_volume(r):
    return 4.0 / 3.0 * math.pi * r ** 3


def cap_volume(radius, height):
    return math.pi * height ** 2 * (3 * radius - height) / 3


def lens_by_caps(r1, r2, d):
    """Independent check: the lens is two spherical caps cut by the plane of the intersection circle."""
    x1 = (d ** 2 + r1 ** 2 - r2 ** 2) / (2 * d)
    return cap_volume(r1, r1 - x1) + cap_volume(r2, r2 - (d - x1))


def test_porosity_of_separate_spheres_is_exact():
    positions = np.array([[2, 2, 2], [6, 2, 2], [2, 6, 6], [7, 7, 7]], float) * NM
    radii = np.array([1.0, 1.5, 0.5, 1.2]) * NM
    box = np.array([10, 10, 10]) * NM
    expected = 1 - sum(sphere_volume(r) for r in radii) / 1e-24
    assert porosity(positions, radii, box) == pytest.approx(expected, rel=1e-14)


@pytest.mark.parametrize("r1, r2, d", [(1.0, 1.0, 1.5), (1.0, 2.0, 2.5), (2.0, 1.2, 1.0), (1.0, 1.0, 1.98)])
def test_lens_volume_matches_two_caps(r1, r2, d):
    assert lens_volume(r1, r2, d) == pytest.approx(lens_by_caps(r1, r2, d), rel=1e-12)


def test_lens_volume_limits():
    assert lens_volume(1.0, 1.0, 2.0) == 0.0
    assert lens_volume(1.0, 1.0, 3.0) == 0.0
    assert lens_volume(1.0, 3.0, 1.5) == pytest.approx(sphere_volume(1.0))  # small sphere inside the big one
    # equal spheres: pi (4R + d)(2R - d)^2 / 12
    assert lens_volume(1.0, 1.0, 1.2) == pytest.approx(math.pi * (4 + 1.2) * 0.8 ** 2 / 12, rel=1e-13)


def test_porosity_of_two_overlapping_spheres():
    r1, r2, d = 2.0 * NM, 1.5 * NM, 2.5 * NM
    positions = np.array([[5, 5, 5], [5 + 2.5, 5, 5]]) * NM
    box = np.full(3, 12 * NM)
    solid = sphere_volume(r1) + sphere_volume(r2) - lens_by_caps(r1, r2, d)
    assert solid_volume(positions, [r1, r2], box) == pytest.approx(solid, rel=1e-12)
    assert porosity(positions, [r1, r2], box) == pytest.approx(1 - solid / np.prod(box), rel=1e-12)


def test_porosity_through_the_periodic_face():
    """The same overlapping pair, split across the x face, has the same porosity when periodic."""
    r, d = 1.0 * NM, 1.5 * NM
    box = np.full(3, 8 * NM)
    inside = np.array([[3, 4, 4], [3 + d / NM, 4, 4]]) * NM
    wrapped = np.array([[7.7, 4, 4], [7.7 + d / NM - 8, 4, 4]]) * NM   # second centre at x = 1.2 nm
    expected = 1 - (2 * sphere_volume(r) - lens_by_caps(r, r, d)) / np.prod(box)
    assert porosity(inside, [r, r], box) == pytest.approx(expected, rel=1e-12)
    assert porosity(wrapped, [r, r], box, periodic=(True, True, True)) == pytest.approx(expected, rel=1e-12)
    # without the wrap the two spheres are 6.5 nm apart and do not overlap
    assert porosity(wrapped, [r, r], box, periodic=(False, True, True)) == pytest.approx(
        1 - 2 * sphere_volume(r) / np.prod(box), rel=1e-12)


def test_porosity_matches_monte_carlo_for_pair_overlaps():
    rng = np.random.default_rng(3)
    box = np.full(3, 10 * NM)
    positions = np.array([[1.0, 5, 5], [9.4, 5, 5], [5, 5, 2], [5, 5, 3.6]]) * NM  # pairs overlap, no triple
    radii = np.array([1.0, 0.9, 1.1, 0.8]) * NM
    samples = rng.uniform(0, 1, (400_000, 3)) * box
    delta = samples[:, None, :] - positions[None, :, :]
    delta -= box * np.round(delta / box)
    covered = np.any(np.sum(delta ** 2, axis=2) <= radii ** 2, axis=1)
    mc = 1 - covered.mean()
    assert porosity(positions, radii, box) == pytest.approx(mc, abs=4 * math.sqrt(mc * (1 - mc) / len(samples)))


def test_g_of_r_tends_to_one_for_uniform_random_points():
    rng = np.random.default_rng(7)
    box = np.array([1.0, 1.0, 1.0]) * 1e-7
    points = rng.uniform(0, 1, (3000, 3)) * box
    r, g = radial_distribution(points, box, r_max_m=0.4e-7, bins=20, periodic=True)
    assert r.shape == g.shape == (20,)
    assert np.mean(g[5:]) == pytest.approx(1.0, abs=0.02)
    assert np.all(np.abs(g[10:] - 1) < 0.1)
    # free box: the guard zone keeps the estimate unbiased
    r, g = radial_distribution(points, box, r_max_m=0.2e-7, bins=10, periodic=False)
    assert np.mean(g[3:]) == pytest.approx(1.0, abs=0.05)


def test_g_of_r_rejects_a_range_beyond_half_the_box():
    with pytest.raises(InputError):
        radial_distribution(np.zeros((3, 3)), np.ones(3), r_max_m=0.6, bins=10)


def cubic_lattice(cells, spacing):
    grid = np.stack(np.meshgrid(*[np.arange(cells)] * 3, indexing="ij"), -1).reshape(-1, 3)
    return (grid + 0.5) * spacing, np.full(3, cells * spacing)


def test_coordination_of_a_simple_cubic_lattice():
    radius = 1 * NM
    positions, box = cubic_lattice(4, 2 * radius)
    radii = np.full(len(positions), radius)
    counts, histogram, mean = coordination(64, find_contacts(positions, radii, box, periodic=True))
    assert np.all(counts == 6) and histogram == {6: 64} and mean == 6.0
    counts, histogram, mean = coordination(64, find_contacts(positions, radii, box, periodic=False))
    assert histogram == {3: 8, 4: 24, 5: 24, 6: 8}  # corners, edges, faces, inside
    assert mean == pytest.approx(2 * 144 / 64)


def test_coordination_counts_each_pair_once():
    counts, histogram, mean = coordination(4, [(0, 1), (1, 0), (1, 2)])
    np.testing.assert_array_equal(counts, [1, 2, 1, 0])
    assert histogram == {0: 1, 1: 2, 2: 1} and mean == 1.0


def test_analyze_a_periodic_cubic_lattice():
    radius = 1 * NM
    positions, box = cubic_lattice(6, 2 * radius)
    structure = Structure(positions=positions, radii=np.full(len(positions), radius), box=box)
    report = analyze_structure(structure)
    json.dumps(report)  # JSON-ready
    assert report["n"] == 216
    assert report["porosity"] == pytest.approx(1 - math.pi / 6, rel=1e-12)
    assert report["volume_fraction"] == pytest.approx(math.pi / 6, rel=1e-12)
    assert report["mean_coordination"] == 6.0 and report["coordination_histogram"] == {"6": 216}
    assert report["dead_end_fraction"] == 0.0 and report["dangling_fraction"] == 0.0
    assert report["clusters"] == 1 and report["largest_cluster_fraction"] == 1.0
    assert report["g_r_first_peak_m"] == pytest.approx(2 * radius, abs=0.1 * radius)  # one bin: r_mean / 10
    assert report["contacts"] == 3 * 216 and report["contacts_source"].startswith("found")
    assert set(report["fractal_dimension"]) == {"gyration", "correlation"}
    assert report["fractal_dimension"]["gyration"]["dimension"] is None  # no merge history
    correlation = report["fractal_dimension"]["correlation"]
    assert correlation["estimator"] and correlation["clipped_to_half_box"]
    assert correlation["fit_range_m"] == pytest.approx([4 * radius, 6 * radius])
    # six touching neighbours each hide a cap of height r_p of the N2-inflated sphere (tests/test_surface_area.py)
    probe = 0.182e-9
    hidden = 6 * probe / (2 * (radius + probe))
    assert report["n2_accessible_surface_fraction"] == pytest.approx(1 - hidden, abs=0.03)
    assert report["specific_surface_area_silica_m2_per_kg"] == pytest.approx((1 - hidden) * 3 / (2200 * radius), rel=0.05)


def test_analyze_uses_the_file_contacts_and_counts_dead_ends():
    radius = 1 * NM
    positions = np.array([[k * 2.0, 0, 0] for k in range(5)]) * NM + 5 * NM
    structure = Structure(positions=positions, radii=np.full(5, radius), box=np.full(3, 40 * NM),
                          contacts=np.array([[0, 1], [1, 2]]), periodic=(False, False, False))
    report = analyze_structure(structure)
    assert report["contacts_source"] == "file" and report["contacts"] == 2
    assert report["clusters"] == 3 and report["largest_cluster"] == 3
    assert report["dead_ends"]["isolated"] == 2 and report["dead_ends"]["dangling"] == 3
    assert report["dead_end_fraction"] == 1.0 and report["dangling_fraction"] == pytest.approx(0.6)
    found = analyze_structure(structure, gap_fraction=0.01)
    assert found["contacts"] == 4 and found["clusters"] == 1
