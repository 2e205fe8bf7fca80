"""DLCA generator: the kernel laws, no overlaps, one connected cluster, determinism, fractal dimensions, bad input."""

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
import warp as wp
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components
from scipy.spatial import cKDTree

from aerowarp.errors import InputError
from aerowarp.scene import load_scene
from aerowarp.structure import dlca_kernels as K
from aerowarp.structure.dlca import generate_dlca, place_spheres
from aerowarp.structure.fractal import correlation_dimension, gyration_dimension
from aerowarp.structure.params import DLCAParams
from aerowarp.structure.structure import load_structure

ROOT = Path(__file__).resolve().parents[1]
R_MEAN, R_STD = 3.75e-9, 1.25e-9
E_R3 = R_MEAN ** 3 + 3 * R_MEAN * R_STD ** 2  # E[r^3] of the (barely truncated) Gaussian [m^3]


def params_at(fraction: float, particles: int, seed: int = 1, **changes) -> DLCAParams:
    """Table 6 radii in a cube sized for the given expected solid volume fraction [1]."""
    edge = (particles * 4.0 / 3.0 * math.pi * E_R3 / fraction) ** (1.0 / 3.0)
    return DLCAParams(particles=particles, box_m=(edge,) * 3, seed=seed, **changes)


def gaps(structure):
    """Every pair's gap / smaller radius [1] within reach, periodic images included."""
    tree = cKDTree(structure.positions, boxsize=structure.box)
    pairs = tree.query_pairs(2.05 * structure.radii.max(), output_type="ndarray")
    d = structure.positions[pairs[:, 1]] - structure.positions[pairs[:, 0]]
    d -= structure.box * np.round(d / structure.box)
    r_i, r_j = structure.radii[pairs[:, 0]], structure.radii[pairs[:, 1]]
    return (np.linalg.norm(d, axis=1) - r_i - r_j) / np.minimum(r_i, r_j)


@pytest.fixture(scope="module")
def dense():
    """10 % solid, 400 particles: quick, crowded enough for conflicts, rounds and periodic contacts."""
    return generate_dlca(params_at(0.10, 400, step_length_m=R_MEAN))


@pytest.fixture(scope="module")
def dilute():
    """Three runs at 1 % solid, 1500 particles, step Delta = r_mean (Table 6: 0.8 r_mean; larger for speed).

    One history holds few large clusters (single runs scatter by +-0.05 in Df); three pooled agree to 0.01.
    """
    return [generate_dlca(params_at(0.01, 1500, seed=seed, step_length_m=R_MEAN)) for seed in (1, 2, 3)]


# ------------------------------------------------------------------------------------- laws ---

@wp.kernel
def _swept(rel: wp.array(dtype=wp.vec3d), disp: wp.array(dtype=wp.vec3d), contact: wp.array(dtype=wp.float64),
           out: wp.array(dtype=wp.float64)):
    i = wp.tid()
    out[i] = K.swept_contact_fraction(rel[i], disp[i], contact[i])


@wp.kernel
def _image(d: wp.array(dtype=wp.vec3d), box: wp.vec3d, out: wp.array(dtype=wp.vec3d), wrapped: wp.array(dtype=wp.vec3d)):
    i = wp.tid()
    out[i] = K.minimum_image(d[i], box)
    wrapped[i] = K.wrap_position(d[i], box)


def test_swept_contact_fraction_analytic_cases():
    rel = [(10.0, 0, 0), (10.0, 0, 0), (10.0, 1.0, 0), (10.0, 3.0, 0), (-10.0, 0, 0), (2.0, 0, 0), (2.0, 0, 0), (4.0, 0, 0)]
    disp = [(4.0, 0, 0), (20.0, 0, 0), (20.0, 0, 0), (20.0, 0, 0), (4.0, 0, 0), (1.0, 0, 0), (-1.0, 0, 0), (1.0, 0, 0)]
    contact = [2.0] * 8
    out = wp.zeros(8, dtype=wp.float64)
    wp.launch(_swept, 8, inputs=[wp.array(rel, dtype=wp.vec3d), wp.array(disp, dtype=wp.vec3d),
                                 wp.array(contact, dtype=wp.float64), out])
    t = out.numpy()
    assert t[0] == 1.0  # stops 8 short of contact: no contact within the step
    assert t[1] == pytest.approx(8.0 / 20.0)  # head-on: contact after (10 - 2) / 20
    assert t[2] == pytest.approx((10.0 - math.sqrt(4.0 - 1.0)) / 20.0)  # offset 1: x = 10 - sqrt(R^2 - b^2)
    assert t[3] == 1.0  # offset 3 > R: passes by
    assert t[4] == 1.0  # moving away
    assert t[5] == 0.0 and t[6] == 1.0  # already touching: blocked towards, free away
    assert t[7] == 1.0  # ends at centre distance 3 > 2: free


def test_minimum_image_and_wrap():
    box = (1.0, 2.0, 4.0)
    d = wp.array([(0.6, -1.2, 1.9), (-0.4, 2.5, -4.5)], dtype=wp.vec3d)
    out, wrapped = wp.zeros(2, dtype=wp.vec3d), wp.zeros(2, dtype=wp.vec3d)
    wp.launch(_image, 2, inputs=[d, wp.vec3d(*box), out, wrapped])
    np.testing.assert_allclose(out.numpy(), [(-0.4, 0.8, 1.9), (-0.4, 0.5, -0.5)], atol=1e-12)
    np.testing.assert_allclose(wrapped.numpy(), [(0.6, 0.8, 1.9), (0.6, 0.5, 3.5)], atol=1e-12)


def test_selection_moves_clusters_with_probability_size_to_alpha_and_isotropic_steps():
    """Half the clusters have 10 particles: they move with probability 10^-0.55; steps are isotropic."""
    n, alpha, step = 40_000, -0.55, 3e-9
    root = wp.array(np.arange(n), dtype=int)
    size = wp.array(np.where(np.arange(n) % 2 == 0, 1, 10), dtype=int)
    state, steps = wp.zeros(n, dtype=int), wp.zeros(n, dtype=wp.vec3d)
    priority, movers, count = wp.zeros(n, dtype=int), wp.zeros(n, dtype=int), wp.zeros(3, dtype=int)
    wp.launch(K.select_clusters, n, inputs=[root, size, 1, alpha, 12345, step, state, steps, priority, movers, count])
    moved = state.numpy() == 1
    assert moved[0::2].all()
    p10, sigma = 10 ** alpha, math.sqrt(10 ** alpha * (1 - 10 ** alpha) / (n / 2))
    assert abs(moved[1::2].mean() - p10) < 4 * sigma
    assert count.numpy()[0] == moved.sum()
    s = steps.numpy()[moved]
    np.testing.assert_allclose(np.linalg.norm(s, axis=1), step, rtol=1e-12)
    assert np.all(np.abs(s.mean(axis=0)) < 4 * step / math.sqrt(3 * len(s)))
    np.testing.assert_allclose(np.mean(s ** 2, axis=0), step ** 2 / 3, rtol=0.05)


# -------------------------------------------------------------------------------- structures ---

def test_no_overlaps_periodic_images_included(dense):
    assert gaps(dense).min() >= -1e-6
    assert np.all(dense.positions >= 0) and np.all(dense.positions < dense.box)


def test_one_cluster_and_connected_contact_graph(dense):
    n = dense.n
    assert dense.metadata["stop_reason"] == "one_cluster"
    assert np.all(dense.cluster == 0)
    c = dense.contacts
    assert c.shape[1] == 2 and np.all(c[:, 0] < c[:, 1]) and len(np.unique(c, axis=0)) == len(c)
    graph = coo_matrix((np.ones(len(c)), (c[:, 0], c[:, 1])), shape=(n, n))
    assert connected_components(graph, directed=False)[0] == 1
    # every touching pair (gap <= the tolerance) is a contact; a tree needs at least n - 1 of them
    assert len(c) >= n - 1
    assert np.sum(gaps(dense) <= dense.metadata["params"]["contact_gap_fraction"]) == len(c)


def test_merge_history_sizes_and_radius_of_gyration(dense):
    history = dense.merge_history
    assert history.shape == (dense.n - 1, 2)
    assert history[-1, 0] == dense.n and history[:, 0].min() == 2
    # a merged pair of touching spheres has Rg = half the centre distance = (r_i + r_j)/2
    pairs = history[history[:, 0] == 2, 1]
    r = dense.radii
    assert pairs.min() >= r.min() * 0.999 and pairs.max() <= r.max() * 1.001
    assert dense.metadata["volume_fraction"] == pytest.approx(np.sum(4 / 3 * np.pi * r ** 3) / np.prod(dense.box))


def test_final_radius_of_gyration_matches_the_unwrapped_contact_tree(dense):
    """Unwrap the final cluster along a spanning tree of its contacts (minimum image); its Rg is the last entry."""
    assert dense.metadata["winding_contacts"] == 0  # then every spanning tree unwraps the same way
    n, c = dense.n, dense.contacts
    tree = breadth_first_order(coo_matrix((np.ones(len(c)), (c[:, 0], c[:, 1])), shape=(n, n)), 0, directed=False)
    unwrapped = dense.positions.copy()
    order, parent = tree
    for i in order[1:]:
        d = dense.positions[i] - dense.positions[parent[i]]
        unwrapped[i] = unwrapped[parent[i]] + d - dense.box * np.round(d / dense.box)
    rg = np.sqrt(np.mean(np.sum((unwrapped - unwrapped.mean(axis=0)) ** 2, axis=1)))
    assert dense.merge_history[-1, 1] == pytest.approx(rg, rel=1e-9)


def test_same_seed_same_structure_and_file_different_seed_differs(tmp_path):
    params = params_at(0.10, 150, seed=5)
    first, second = generate_dlca(params), generate_dlca(params)
    for name in ("positions", "radii", "box", "contacts", "cluster", "merge_history"):
        assert np.array_equal(getattr(first, name), getattr(second, name)), name
    assert first.metadata == second.metadata
    first.save(tmp_path / "a.npz")
    second.save(tmp_path / "b.npz")
    with np.load(tmp_path / "a.npz") as a, np.load(tmp_path / "b.npz") as b:
        assert sorted(a.files) == sorted(b.files)
        for name in a.files:
            assert a[name].tobytes() == b[name].tobytes(), name
    loaded = load_structure(tmp_path / "a.npz")
    assert np.array_equal(loaded.positions, first.positions) and loaded.metadata["seed"] == 5
    other = generate_dlca(dataclasses.replace(params, seed=6))
    assert not np.array_equal(other.positions, first.positions)


def test_two_spheres_stop_at_contact_and_stick():
    """Two spheres in a small periodic box walk until their first contact, which the cut makes exact."""
    params = DLCAParams(particles=2, box_m=(40e-9,) * 3, radius_mean_m=3e-9, radius_std_m=0.0,
                        step_length_m=2e-9, seed=4, contact_gap_fraction=0.0)
    s = generate_dlca(params)
    assert s.metadata["stop_reason"] == "one_cluster" and s.metadata["sweeps"] > 1
    g = gaps(s)
    assert g.size == 1 and 0.0 <= g[0] <= 1e-6  # touching to rounding, never overlapping
    assert np.array_equal(s.contacts, [[0, 1]])
    assert s.merge_history[0, 1] == pytest.approx(3e-9, rel=1e-6)  # Rg of two touching spheres = r


def _winding_contacts(structure, members):
    """Contacts inside ``members`` that disagree with an unwrapping along a spanning tree (minimum image)."""
    n, c = structure.n, structure.contacts
    inside = np.isin(c[:, 0], members) & np.isin(c[:, 1], members)
    c = c[inside]
    order, parent = breadth_first_order(coo_matrix((np.ones(len(c)), (c[:, 0], c[:, 1])), shape=(n, n)),
                                        members[0], directed=False)
    unwrapped = structure.positions.copy()
    for i in order[1:]:
        d = structure.positions[i] - structure.positions[parent[i]]
        unwrapped[i] = unwrapped[parent[i]] + d - structure.box * np.round(d / structure.box)
    d = structure.positions[c[:, 1]] - structure.positions[c[:, 0]]
    d -= structure.box * np.round(d / structure.box)
    return int(np.sum(np.abs(unwrapped[c[:, 1]] - unwrapped[c[:, 0]] - d).max(axis=1) > 0.25 * structure.box.min()))


def test_gelation_stops_at_the_first_cluster_that_wraps_the_box():
    """Table 6, seed 3: a contact closes a loop through the periodic images before one cluster is left."""
    s = generate_dlca(DLCAParams(seed=3, stop="gelation"))
    assert s.metadata["stop_reason"] == "gelation" and s.metadata["clusters"] > 1
    assert s.metadata["first_winding_sweep"] == s.metadata["sweeps"]
    labels, counts = np.unique(s.cluster, return_counts=True)
    wrapping = [_winding_contacts(s, np.flatnonzero(s.cluster == label)) for label in labels[counts > 1]]
    assert sum(wrapping) == s.metadata["winding_contacts"] >= 1
    assert gaps(s).min() >= -1e-6


def test_progress_bar_on_stderr(capsys):
    generate_dlca(params_at(0.10, 60), progress=True)
    captured = capsys.readouterr()
    assert "DLCA merges" in captured.err and captured.out == ""


def test_table6_scene_is_generated():
    scene = load_scene(ROOT / "scenes" / "table6_dlca.toml")
    s = generate_dlca(scene.get("structure"), source="table6_dlca.toml")
    assert s.n == 1200 and s.metadata["clusters"] == 1
    assert gaps(s).min() >= -1e-6
    assert s.metadata["porosity"] == pytest.approx(1 - 0.353, abs=0.03)  # E[r^3] estimate: 35.3 % solid


@pytest.mark.slow
def test_dilute_gyration_dimension_is_dlca(dilute):
    """3D off-lattice DLCA: Df ~ 1.78, k0 ~ 1.3, fitted over clusters of 10 to N/8 = 187 particles.

    Larger clusters (Rg ~ 20 a and more in a ~100 a box) start to interpenetrate at 1 % solid and
    cross over towards the space-filling gel, which lifts the fit; 1 % itself lifts Df a little
    above the dilute limit (this generator: 1.83, k0 1.1, pooled over the three runs).
    """
    for structure in dilute:
        assert structure.metadata["volume_fraction"] == pytest.approx(0.01, rel=0.05)
    history = np.concatenate([s.merge_history for s in dilute])
    fit = gyration_dimension(history, R_MEAN, min_size=10, max_size=1500 // 8)
    assert fit.fit_range == (10.0, 187.0) and fit.points >= 10
    assert 1.7 <= fit.dimension <= 1.9
    assert 0.9 <= fit.prefactor <= 1.6


@pytest.mark.slow
def test_correlation_dimension_rises_with_volume_fraction(dilute):
    """C(r) ~ r^D over [4 r_mean, 16 r_mean] on the final gel: ~1.9 at 1 %, rising towards 3.

    This generator: 1.89 (1 %), 2.34 (5 %), 2.79 (10 %) for the true solid fraction; the reference
    figures (1.9-2.0, 2.45, 2.85) match it at a third more solid, i.e. if the reference's
    fraction counts 4/3 pi r_mean^3 per sphere (E[r^3] = 1.33 r_mean^3 here): see benchmarks/README.md.
    """
    def dimension(structure):
        r = float(np.mean(structure.radii))
        return correlation_dimension(structure.positions, structure.radii, structure.box, 4 * r, 16 * r).dimension

    d1 = float(np.mean([dimension(s) for s in dilute]))
    d5 = dimension(generate_dlca(params_at(0.05, 1000, step_length_m=R_MEAN)))
    d10 = dimension(generate_dlca(params_at(0.10, 1000, step_length_m=R_MEAN)))
    assert 1.8 <= d1 <= 2.05
    assert 2.2 <= d5 <= 2.6
    assert 2.6 <= d10 <= 3.0
    assert d5 - d1 > 0.2 and d10 - d5 > 0.2


# --------------------------------------------------------------------------------- bad input ---

@pytest.mark.parametrize("changes, field", [
    (dict(radius_mean_m=-1e-9), "structure.radius_mean_m"),
    (dict(box_m=(1e-7, 0.0, 1e-7)), "structure.box_m"),
    (dict(box_m=(1e-7, -1e-7, 1e-7)), "structure.box_m"),
    (dict(particles=5000), "structure.particles"),  # 5000 Table 6 spheres would fill 147 % of (100 nm)^3
    (dict(particles=2, box_m=(2e-8,) * 3), "structure.box_m"),  # an edge below twice the reach
])
def test_bad_input_names_the_field(changes, field):
    params = dataclasses.replace(DLCAParams(), **changes)
    with pytest.raises(InputError) as error:
        generate_dlca(params, source="scene.toml")
    assert error.value.field == field and "scene.toml" in str(error.value)


def test_unplaceable_volume_fraction_below_the_early_limit_stalls_with_an_input_error():
    """40 % of equal spheres is beyond random sequential addition (~38 %): placement stalls."""
    rng = np.random.default_rng(0)
    radii = np.full(400, 1.0)
    box = np.full(3, (400 * 4 / 3 * np.pi / 0.40) ** (1 / 3))
    with pytest.raises(InputError) as error:
        place_spheres(rng, radii, box, "scene.toml", trials=4, trial_budget=400, max_idle_rounds=5)
    assert error.value.field == "structure.particles" and "larger box" in error.value.fix


def test_a_placement_that_stalls_near_the_packing_limit_finishes_in_the_largest_voids():
    """The small thesis scene's seed 4 draws radii that fill 38.6 % of its box: random trials alone stall
    with 2 spheres left; the second attempt puts stragglers into the largest voids, without contacts.
    A placement that never stalls is exactly the random one."""
    from aerowarp.structure.dlca import _random_sequential_addition, draw_radii
    root = Path(__file__).resolve().parents[1]
    params = load_scene(root / "scenes/thesis_compression_small.toml", {"structure.seed": 4}).structure
    rng = np.random.Generator(np.random.PCG64(params.seed))
    radii, box = draw_radii(rng, params), np.asarray(params.box_m)
    positions = place_spheres(rng, radii, box, "scene.toml", params.contact_gap_fraction)
    pairs = cKDTree(positions, boxsize=box).query_pairs(2 * radii.max(), output_type="ndarray")
    d = positions[pairs[:, 1]] - positions[pairs[:, 0]]
    d -= box * np.round(d / box)
    assert np.all(np.linalg.norm(d, axis=1) > radii[pairs[:, 0]] + radii[pairs[:, 1]])
    plain = load_scene(root / "scenes/thesis_compression_small.toml").structure
    first, second = (np.random.Generator(np.random.PCG64(plain.seed)) for _ in range(2))
    r1, r2 = draw_radii(first, plain), draw_radii(second, plain)
    np.testing.assert_array_equal(place_spheres(first, r1, box, "scene.toml", plain.contact_gap_fraction),
                                  _random_sequential_addition(second, r2, box, "scene.toml", plain.contact_gap_fraction,
                                                              16, None, 80, void_after=None))
