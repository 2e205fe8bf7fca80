"""Dead ends (thesis §6.3) on hand-built graphs, through periodic faces, and pruning / loop closing."""

import numpy as np
import pytest

from aerowarp.errors import InputError
from aerowarp.structure import Structure
from aerowarp.structure.graph import (DeadEnds, close_dead_ends, contact_graph, dead_ends, find_contacts,
                                      prune_dead_ends)


def mask(n, indices):
    out = np.zeros(n, bool)
    out[list(indices)] = True
    return out


def ring(start, length):
    return [(start + k, start + (k + 1) % length) for k in range(length)]


def test_contact_graph_has_every_node_and_no_duplicates():
    graph = contact_graph(5, [(0, 1), (1, 0), (2, 2), (3, 4)])
    assert sorted(graph.nodes) == [0, 1, 2, 3, 4]
    assert sorted(map(sorted, graph.edges)) == [[0, 1], [3, 4]]


def test_contact_graph_rejects_unknown_particles():
    with pytest.raises(InputError):
        contact_graph(3, [(0, 3)])


def test_chain_is_all_dangling_and_has_no_backbone():
    found = dead_ends(6, [(k, k + 1) for k in range(5)])
    assert isinstance(found, DeadEnds)
    assert found.dangling.all()
    assert found.outside_backbone.all()
    assert not found.backbone.any()
    assert not found.isolated.any()
    assert found.bridges == 5 and found.loops == 0


def test_ring_with_tail_tail_dangles_ring_is_backbone():
    # ring 0..5, tail 6-7-8 attached at node 0
    edges = ring(0, 6) + [(0, 6), (6, 7), (7, 8)]
    found = dead_ends(9, edges)
    np.testing.assert_array_equal(found.dangling, mask(9, [6, 7, 8]))
    np.testing.assert_array_equal(found.backbone, mask(9, range(6)))
    np.testing.assert_array_equal(found.outside_backbone, mask(9, [6, 7, 8]))
    assert found.summary()["dangling_fraction"] == pytest.approx(3 / 9)
    assert found.loops == 1 and found.bridges == 3


def test_two_rings_joined_by_a_bridge_path():
    # big ring 0..7, small ring 8..11, bridge path 0-12-13-8
    edges = ring(0, 8) + [(8 + a, 8 + b) for a, b in ring(0, 4)] + [(0, 12), (12, 13), (13, 8)]
    found = dead_ends(14, edges)
    assert not found.dangling.any()
    np.testing.assert_array_equal(found.backbone, mask(14, range(8)))
    np.testing.assert_array_equal(found.outside_backbone, mask(14, range(8, 14)))
    np.testing.assert_array_equal(found.dead_end_loops, mask(14, range(8, 14)))
    summary = found.summary()
    assert summary["bridges"] == 3 and summary["independent_loops"] == 2
    assert summary["outside_backbone"] == 6 and summary["backbone"] == 8


def test_isolated_particles_are_neither_dangling_nor_backbone():
    found = dead_ends(5, ring(0, 3))
    np.testing.assert_array_equal(found.isolated, mask(5, [3, 4]))
    assert not found.dangling.any()
    np.testing.assert_array_equal(found.outside_backbone, mask(5, [3, 4]))


def wrapping_chain(n=10, radius=1.0e-9):
    """n touching spheres on a line along x whose length is exactly the box edge: the last touches the first
    through the periodic face."""
    spacing = 2.0 * radius
    box = np.array([n * spacing, 8 * radius, 8 * radius])
    positions = np.column_stack([(np.arange(n) + 0.5) * spacing, np.full(n, 4 * radius), np.full(n, 4 * radius)])
    return positions, np.full(n, radius), box


def test_chain_closing_through_the_periodic_face_is_a_backbone_loop():
    positions, radii, box = wrapping_chain()
    n = len(radii)
    contacts = find_contacts(positions, radii, box, periodic=(True, True, True), gap_fraction=0.01)
    assert sorted(map(tuple, contacts.tolist())) == sorted([(k, k + 1) for k in range(n - 1)] + [(0, n - 1)])
    found = dead_ends(n, contacts)
    assert found.backbone.all() and not found.dangling.any() and found.loops == 1


def test_same_chain_in_a_closed_box_is_all_dangling():
    positions, radii, box = wrapping_chain()
    n = len(radii)
    for periodic in [(False, False, False), (False, True, True)]:
        contacts = find_contacts(positions, radii, box, periodic=periodic, gap_fraction=0.01)
        assert len(contacts) == n - 1
        found = dead_ends(n, contacts)
        assert found.dangling.all() and not found.backbone.any()


def test_contacts_respect_the_gap_tolerance():
    radius = 1.0e-9
    positions = np.array([[0, 0, 0], [2.005e-9, 0, 0], [0, 2.05e-9, 0]], float) + 5e-9
    radii = np.full(3, radius)
    box = np.full(3, 1e-8)
    assert find_contacts(positions, radii, box, gap_fraction=0.01).tolist() == [[0, 1]]
    assert find_contacts(positions, radii, box, gap_fraction=0.1).tolist() == [[0, 1], [0, 2]]


def hooked_tail(radius=1.0e-9):
    """A square ring of 8 touching spheres (z = 0) and a 3-sphere tail leaving ring sphere 0 upwards (z) and
    bending back over ring sphere 2, with a surface gap of 0.2 radius between the tail's tip and sphere 2."""
    s = 2.0 * radius
    ring_xy = [(0, 0), (1, 0), (2, 0), (2, 1), (2, 2), (1, 2), (0, 2), (0, 1)]
    positions = [(x * s, y * s, 0.0) for x, y in ring_xy]
    positions += [(0.0, 0.0, s), (s, 0.0, 1.05 * s)]      # 8 on top of 0; 9 touches 8, 0.1 r above 1
    positions += [(2 * s, 0.0, 1.1 * s)]                  # 10: the tip, touches 9, gap 0.2 r above 2
    positions = np.array(positions) + 5 * s
    return Structure(positions=positions, radii=np.full(len(positions), radius), box=np.full(3, 20 * s),
                     periodic=(False, False, False))


def test_hooked_tail_dangles_before_closing():
    structure = hooked_tail()
    found = dead_ends(structure.n, find_contacts(structure.positions, structure.radii, structure.box, structure.periodic))
    np.testing.assert_array_equal(found.dangling, mask(11, [8, 9, 10]))


def test_close_dead_ends_turns_the_tail_into_a_loop():
    structure = hooked_tail()
    closed = close_dead_ends(structure, max_gap_fraction=0.3)
    record = closed.metadata["loop_closing"]
    assert record["pairs"] == [[2, 10]]
    np.testing.assert_array_equal(closed.contacts[record["first_new_contact"]:], [[2, 10]])
    before = dead_ends(structure.n, find_contacts(structure.positions, structure.radii, structure.box, structure.periodic))
    after = dead_ends(closed.n, closed.contacts)
    assert after.fraction(after.dangling) < before.fraction(before.dangling)
    assert after.backbone.all()
    np.testing.assert_array_equal(closed.positions, structure.positions)  # nothing moves


def test_close_dead_ends_leaves_tips_without_a_candidate_alone():
    closed = close_dead_ends(hooked_tail(), max_gap_fraction=0.1)
    assert closed.metadata["loop_closing"]["pairs"] == []
    assert dead_ends(closed.n, closed.contacts).dangling.sum() == 3


def test_close_dead_ends_needs_a_cycle_not_a_join():
    """Two separate chains whose tips nearly touch: joining them makes no loop, so nothing is added."""
    radius = 1.0e-9
    s = 2 * radius
    a = [(k * s, 0.0, 0.0) for k in range(3)]
    b = [(2 * s + s + 0.1 * radius + k * s, 0.0, 0.0) for k in range(3)]
    structure = Structure(positions=np.array(a + b) + 5 * s, radii=np.full(6, radius), box=np.full(3, 20 * s),
                          periodic=(False, False, False))
    closed = close_dead_ends(structure, max_gap_fraction=0.5)
    assert closed.metadata["loop_closing"]["pairs"] == []


@pytest.mark.parametrize("mode", ["outside_backbone", "dangling"])
def test_prune_dead_ends_leaves_none(mode):
    structure = hooked_tail()
    pruned = prune_dead_ends(structure, mode=mode)
    assert pruned.n == 8
    assert pruned.metadata["pruned"] == {"mode": mode, "removed": 3, "n_before": 11}
    found = dead_ends(pruned.n, pruned.contacts)
    assert not found.dangling.any() and not found.outside_backbone.any()
    np.testing.assert_allclose(pruned.positions, structure.positions[:8])


def test_prune_modes_differ_on_a_hanging_loop():
    edges = ring(0, 8) + [(8 + a, 8 + b) for a, b in ring(0, 4)] + [(0, 12), (12, 13), (13, 8)]
    structure = Structure(positions=np.random.default_rng(0).uniform(0, 1e-8, (14, 3)), radii=np.full(14, 1e-10),
                          box=np.full(3, 1e-8), contacts=np.array(edges), cluster=np.arange(14))
    assert prune_dead_ends(structure, mode="dangling").n == 14
    backbone = prune_dead_ends(structure, mode="outside_backbone")
    assert backbone.n == 8
    np.testing.assert_array_equal(backbone.cluster, np.arange(8))
    assert sorted(map(tuple, backbone.contacts.tolist())) == sorted(tuple(sorted(e)) for e in ring(0, 8))


def test_prune_rejects_an_unknown_mode():
    with pytest.raises(InputError):
        prune_dead_ends(hooked_tail(), mode="everything")


def test_loop_closing_on_a_dlca_aggregate():
    """On a real (periodic) DLCA tree the rule closes tips within the tolerance and the dangling fraction falls."""
    from aerowarp.structure.dlca import generate_dlca
    from aerowarp.structure.graph import pair_distances
    from aerowarp.structure.params import DLCAParams

    structure = generate_dlca(DLCAParams(particles=80, box_m=(5e-8, 5e-8, 5e-8), seed=2))
    before = dead_ends(structure.n, structure.contacts)
    closed = close_dead_ends(structure, max_gap_fraction=0.5)
    pairs = np.array(closed.metadata["loop_closing"]["pairs"]).reshape(-1, 2)
    assert len(pairs) > 0
    after = dead_ends(closed.n, closed.contacts)
    assert after.fraction(after.dangling) < before.fraction(before.dangling)
    assert after.loops == before.loops + len(pairs)  # every new contact closes one independent loop
    near, d = pair_distances(structure.positions, structure.box, structure.periodic, 1e-7 / 4)
    gaps = {tuple(p): dist - structure.radii[p[0]] - structure.radii[p[1]] for p, dist in zip(near.tolist(), d)}
    for i, j in pairs.tolist():
        assert gaps[(i, j)] <= 0.5 * min(structure.radii[i], structure.radii[j])
    pruned = prune_dead_ends(closed)
    assert pruned.n == after.backbone.sum()
    assert not dead_ends(pruned.n, pruned.contacts).outside_backbone.any()
