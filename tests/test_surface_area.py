"""Specific surface area (the BET counterpart of thesis Table 4) against analytic sphere geometry."""

import numpy as np
import pytest

from aerowarp.structure.surface import accessible_fractions, specific_surface_area

POINTS = 4000   # fine sampling for the analytic checks (error ~1/POINTS per cap edge)


def test_an_isolated_sphere_keeps_its_whole_surface():
    radius, density = 3.75e-9, 2200.0
    ssa = specific_surface_area([[0.0, 0.0, 0.0]], [radius], density, probe_radius_m=0.2e-9)
    assert ssa == pytest.approx(3.0 / (density * radius), rel=1e-12)   # 4 pi R^2 / (rho 4/3 pi R^3)


def test_two_spheres_lose_the_cap_the_probe_cannot_reach():
    """Equal spheres R at distance d, probe r_p: each loses the cap of height h = R + r_p - d/2 of its
    inflated sphere, the fraction h / (2 (R + r_p)) of its surface (Archimedes: cap area 2 pi r h)."""
    radius, probe, distance = 1.0, 0.3, 1.8
    fractions = accessible_fractions([[0, 0, 0], [distance, 0, 0]], [radius, radius], probe, points_per_sphere=POINTS)
    reach = radius + probe
    expected = 1.0 - (reach - distance / 2.0) / (2.0 * reach)
    assert fractions == pytest.approx([expected, expected], abs=2e-3)


def test_simple_cubic_lattice_loses_six_caps_per_sphere():
    """Touching spheres on a simple cubic lattice (spacing 2R), periodic: six caps of height r_p each."""
    radius, probe, cells = 1.0, 0.1, 3
    spacing = 2.0 * radius
    grid = np.arange(cells) * spacing + radius
    positions = np.stack(np.meshgrid(grid, grid, grid, indexing="ij"), axis=-1).reshape(-1, 3)
    box = np.full(3, cells * spacing)
    fractions = accessible_fractions(positions, np.full(len(positions), radius), probe, box=box,
                                     periodic=(True, True, True), points_per_sphere=POINTS)
    expected = 1.0 - 6.0 * probe / (2.0 * (radius + probe))
    assert fractions == pytest.approx(np.full(len(positions), expected), abs=3e-3)


def test_a_neighbour_through_a_periodic_face_counts_like_one_inside():
    radius, probe, box = 1.0, 0.2, np.array([10.0, 10.0, 10.0])
    inside = accessible_fractions([[4.0, 5, 5], [5.9, 5, 5]], [radius, radius], probe, box=box, periodic=(True, True, False))
    across = accessible_fractions([[0.5, 5, 5], [8.6, 5, 5]], [radius, radius], probe, box=box, periodic=(True, True, False))
    free = accessible_fractions([[0.5, 5, 5], [8.6, 5, 5]], [radius, radius], probe, box=box)
    assert across == pytest.approx(inside, abs=1e-12)
    assert free == pytest.approx([1.0, 1.0])


def test_compaction_lowers_the_surface_area():
    rng = np.random.default_rng(3)
    positions = rng.uniform(0.0, 10.0, (200, 3))
    radii = np.full(200, 0.6)
    loose = specific_surface_area(positions, radii, 1.0, probe_radius_m=0.1)
    dense = specific_surface_area(positions * [1.0, 1.0, 0.5], radii, 1.0, probe_radius_m=0.1)
    assert dense < loose < 3.0 / 0.6


def test_bad_probe_is_refused():
    from aerowarp.errors import InputError
    with pytest.raises(InputError, match="probe_radius_m"):
        accessible_fractions([[0, 0, 0]], [1.0], -0.1)


def test_a_run_logs_the_surface_area_on_its_schedule():
    from aerowarp.api import simulate
    from aerowarp.fit.selftest import CI_SCENE
    from aerowarp.scene import parse_scene
    raw = {**CI_SCENE, "protocol": {**CI_SCENE["protocol"], "target_strain": 0.3, "log_rows": 40, "surface_area_rows": 4}}
    result = simulate(parse_scene(raw, "test"))
    column = result.curve["specific_surface_area_m2_per_kg"]
    measured = np.isfinite(column)
    assert measured[0] and measured[-1] and 4 <= measured.sum() <= 7
    initial, final = (result.summary[f"specific_surface_area_{k}_m2_per_kg"] for k in ("initial", "final"))
    assert initial == column[measured][0] and final == column[measured][-1]
    assert 0.0 < final < initial < 3.0 / (2200.0 * 1e-9)   # below the area of free spheres of radius >= 1 nm
