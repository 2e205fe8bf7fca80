"""The contact graph of a structure, its dead ends (thesis §6.3, Figs 23 and 27), and two ways to remove them.

Thesis §6.3: "Dead ends are clusters connected to the backbone of the aerogel at only one point";
they carry no load and detach under compression (Fig. 27). The conclusions ask for "an algorithm
[...] that will eliminate the dead-end particles or transform the dead-end particles to form
loops": :func:`prune_dead_ends` does the first, :func:`close_dead_ends` the second.

Graph terms used here:

* the *contact graph* has one node per particle and one edge per touching pair. In a periodic box
  it is the index graph: a pair touching through the boundary is an ordinary edge, so a chain that
  wraps around the box and meets itself is a loop.
* *dangling* particles are removed by iteratively deleting degree-1 nodes (the nodes outside the
  2-core, minus the isolated ones): the dangling trees.
* the *backbone* is the largest 2-edge-connected component (the largest set of particles that stays
  connected whatever single contact breaks). Everything else is *outside the backbone*: the dangling
  trees, and the loops hanging from the backbone by one bridge, which are the thesis's
  "clusters connected to the backbone at only one point".
"""

from __future__ import annotations

import dataclasses

import networkx as nx
import numpy as np
from scipy.spatial import cKDTree

from ..errors import InputError
from .structure import Structure

DEFAULT_CONTACT_GAP_FRACTION = 0.01


def unique_pairs(edges) -> np.ndarray:
    """Undirected index pairs as an (M,2) int64 array: each row sorted, no duplicates, no self pairs."""
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    edges = np.sort(edges, axis=1)
    edges = edges[edges[:, 0] != edges[:, 1]]
    if edges.size == 0:
        return np.zeros((0, 2), np.int64)
    return np.unique(edges, axis=0)


def periodic_axes(periodic, ndim: int = 3) -> tuple[bool, ...]:
    """``periodic`` given as one bool or one bool per axis, as a tuple of ``ndim`` bools."""
    if np.ndim(periodic) == 0:
        return (bool(periodic),) * ndim
    axes = tuple(bool(p) for p in periodic)
    if len(axes) != ndim:
        raise InputError("periodic", None, f"has {len(axes)} values for {ndim} axes", f"give one bool or {ndim} bools")
    return axes


def periodic_tree(positions, box, periodic) -> cKDTree:
    """A cKDTree on ``positions`` [m] that wraps along the periodic axes of ``box`` [m].

    Along a periodic axis the points are wrapped into [0, box); along a free axis scipy's boxsize
    is 0 (no wrap) and the points stay where they are.
    """
    positions = np.asarray(positions, np.float64).reshape(-1, 3)
    box = np.asarray(box, np.float64)
    axes = np.array(periodic_axes(periodic))
    if not axes.any():
        return cKDTree(positions)
    wrapped = positions.copy()
    wrapped[:, axes] = np.mod(wrapped[:, axes], box[axes])
    wrapped[:, axes] = np.where(wrapped[:, axes] >= box[axes], 0.0, wrapped[:, axes])  # mod rounding to L
    return cKDTree(wrapped, boxsize=np.where(axes, box, 0.0))


def pair_distances(positions, box, periodic, max_distance_m: float) -> tuple[np.ndarray, np.ndarray]:
    """All pairs i<j closer than ``max_distance_m`` [m] (minimum image along periodic axes): (pairs (M,2), d [m])."""
    tree = periodic_tree(positions, box, periodic)
    found = tree.sparse_distance_matrix(tree, max_distance_m, output_type="ndarray")
    keep = found["i"] < found["j"]
    pairs = np.stack([found["i"][keep], found["j"][keep]], axis=1).astype(np.int64)
    order = np.lexsort((pairs[:, 1], pairs[:, 0]))
    return pairs[order].reshape(-1, 2), found["v"][keep][order]


def find_contacts(positions, radii, box, periodic=(True, True, True),
                  gap_fraction: float = DEFAULT_CONTACT_GAP_FRACTION) -> np.ndarray:
    """Touching pairs (M,2): centre distance d [m] <= r_i + r_j + gap_fraction * min(r_i, r_j).

    ``positions`` (N,3) [m], ``radii`` (N,) [m], ``box`` (3,) [m]; along periodic axes the minimum
    image is used, so pairs touching through the boundary are found. ``gap_fraction`` [1].
    """
    radii = np.asarray(radii, np.float64)
    if radii.size < 2:
        return np.zeros((0, 2), np.int64)
    if gap_fraction < 0:
        raise InputError("find_contacts", "gap_fraction", f"{gap_fraction} is negative", "give a gap fraction >= 0")
    reach = 2.0 * radii.max() * (1.0 + gap_fraction)
    pairs, d = pair_distances(positions, box, periodic, reach)
    ri, rj = radii[pairs[:, 0]], radii[pairs[:, 1]]
    touching = d <= ri + rj + gap_fraction * np.minimum(ri, rj)
    return pairs[touching]


def structure_contacts(structure: Structure, gap_fraction: float | None = None) -> np.ndarray:
    """The structure's contacts, or the touching pairs found with :func:`find_contacts` when it has none.

    ``gap_fraction`` [1] defaults to the generator's ``contact_gap_fraction`` recorded in the
    metadata, else 0.01.
    """
    if structure.contacts is not None and gap_fraction is None:
        return unique_pairs(structure.contacts)
    return find_contacts(structure.positions, structure.radii, structure.box, structure.periodic,
                         contact_gap_fraction(structure, gap_fraction))


def contact_gap_fraction(structure: Structure, gap_fraction: float | None = None) -> float:
    """The gap tolerance [1] to find contacts with: the one given, the generator's, or 0.01."""
    if gap_fraction is not None:
        return float(gap_fraction)
    recorded = structure.metadata.get("contact_gap_fraction", structure.metadata.get("params", {}).get("contact_gap_fraction"))
    return float(recorded) if recorded is not None else DEFAULT_CONTACT_GAP_FRACTION


def contact_graph(n: int, edges) -> nx.Graph:
    """The undirected contact graph: nodes 0..n-1, one edge per touching pair in ``edges`` (M,2)."""
    edges = unique_pairs(edges)
    if edges.size and (edges.min() < 0 or edges.max() >= n):
        raise InputError("contacts", None, "refer to particles that do not exist", f"indices must lie in 0..{n - 1}")
    graph = nx.Graph()
    graph.add_nodes_from(range(int(n)))
    graph.add_edges_from(map(tuple, edges.tolist()))
    return graph


@dataclasses.dataclass(frozen=True)
class DeadEnds:
    """Dead-end classification of every particle, as (N,) bool masks.

    ``dangling``: removed by iterative pruning of degree-1 nodes (dangling trees; isolated particles
    excluded). ``outside_backbone``: not in the largest 2-edge-connected component (dangling trees,
    loops hanging by one bridge, the bridges' paths, other clusters, isolated particles).
    ``isolated``: no contact. ``backbone``: the largest 2-edge-connected component (empty when the
    graph has no cycle). ``bridges``: number of contacts whose loss disconnects the graph.
    """

    dangling: np.ndarray
    outside_backbone: np.ndarray
    isolated: np.ndarray
    backbone: np.ndarray
    bridges: int
    loops: int

    @property
    def n(self) -> int:
        return int(self.dangling.size)

    @property
    def dead_end_loops(self) -> np.ndarray:
        """Particles outside the backbone that are neither dangling nor isolated: loops hanging by a bridge."""
        return self.outside_backbone & ~self.dangling & ~self.isolated

    def fraction(self, mask: np.ndarray) -> float:
        return float(mask.sum() / self.n) if self.n else 0.0

    def summary(self) -> dict:
        """JSON-ready counts [1] and fractions [1] of each class."""
        return {
            "n": self.n,
            "backbone": int(self.backbone.sum()),
            "outside_backbone": int(self.outside_backbone.sum()),
            "dangling": int(self.dangling.sum()),
            "dead_end_loops": int(self.dead_end_loops.sum()),
            "isolated": int(self.isolated.sum()),
            "bridges": int(self.bridges),
            "independent_loops": int(self.loops),
            "backbone_fraction": self.fraction(self.backbone),
            "outside_backbone_fraction": self.fraction(self.outside_backbone),
            "dangling_fraction": self.fraction(self.dangling),
        }


def _largest(components) -> set:
    """The largest node set; ties go to the one holding the smallest index (deterministic)."""
    best = set()
    for component in components:
        if (len(component), -min(component)) > (len(best), -min(best) if best else 0):
            best = component
    return best


def dead_ends(n: int, edges) -> DeadEnds:
    """Classify the particles of the contact graph (``n`` particles, ``edges`` (M,2)) into dead ends and backbone."""
    graph = contact_graph(n, edges)
    degree = np.array([d for _, d in sorted(graph.degree())], dtype=np.int64).reshape(-1)
    isolated = degree == 0
    core = np.zeros(n, bool)
    core[list(nx.k_core(graph, 2).nodes)] = True
    dangling = ~core & ~isolated
    bridges = list(nx.bridges(graph))
    unbridged = graph.copy()
    unbridged.remove_edges_from(bridges)
    loops_components = [c for c in nx.connected_components(unbridged) if len(c) > 1]
    backbone = np.zeros(n, bool)
    backbone[list(_largest(loops_components))] = True
    cyclomatic = graph.number_of_edges() - n + nx.number_connected_components(graph)
    return DeadEnds(dangling=dangling, outside_backbone=~backbone, isolated=isolated, backbone=backbone,
                    bridges=len(bridges), loops=int(cyclomatic))


def clusters(n: int, edges) -> list[set]:
    """Connected components of the contact graph, largest first."""
    return sorted(nx.connected_components(contact_graph(n, edges)), key=lambda c: (-len(c), min(c)))


def _subset(structure: Structure, keep: np.ndarray, contacts: np.ndarray, metadata: dict) -> Structure:
    """The structure restricted to the particles in ``keep`` (bool mask), contacts reindexed."""
    new_index = np.full(structure.n, -1, np.int64)
    new_index[keep] = np.arange(int(keep.sum()))
    both = keep[contacts[:, 0]] & keep[contacts[:, 1]] if contacts.size else np.zeros(0, bool)
    kept_contacts = new_index[contacts[both]].reshape(-1, 2)
    cluster = None if structure.cluster is None else np.asarray(structure.cluster)[keep]
    return Structure(positions=np.asarray(structure.positions)[keep], radii=np.asarray(structure.radii)[keep],
                     box=np.asarray(structure.box), contacts=kept_contacts, cluster=cluster,
                     periodic=tuple(structure.periodic), metadata=metadata, merge_history=None)


PRUNE_MODES = ("outside_backbone", "dangling")


def prune_dead_ends(structure: Structure, mode: str = "outside_backbone", gap_fraction: float | None = None) -> Structure:
    """Drop the dead-end particles and reindex the contacts (thesis §7: "eliminate the dead-end particles").

    ``mode="outside_backbone"`` keeps only the backbone (largest 2-edge-connected component);
    ``mode="dangling"`` removes the dangling trees and the isolated particles (what remains is the
    2-core: no particle with fewer than two contacts). Contacts come from ``structure.contacts``, or
    are found with ``gap_fraction`` [1] when it has none. ``merge_history`` is dropped (it describes
    the unpruned aggregate); the metadata records what was removed.
    """
    if mode not in PRUNE_MODES:
        raise InputError("prune_dead_ends", "mode", f"{mode!r} is not a pruning mode", f"choose one of {list(PRUNE_MODES)}")
    contacts = structure_contacts(structure, gap_fraction)
    found = dead_ends(structure.n, contacts)
    drop = found.outside_backbone if mode == "outside_backbone" else (found.dangling | found.isolated)
    metadata = dict(structure.metadata)
    metadata["pruned"] = {"mode": mode, "removed": int(drop.sum()), "n_before": structure.n}
    return _subset(structure, ~drop, contacts, metadata)


DEFAULT_CLOSING_GAP_FRACTION = 0.5


def close_dead_ends(structure: Structure, max_gap_fraction: float = DEFAULT_CLOSING_GAP_FRACTION,
                    gap_fraction: float | None = None) -> Structure:
    """Close dangling tips into loops by adding a contact to a nearby particle (thesis §7: "transform the
    dead-end particles to form loops").

    Rule, applied to the tips (degree-1 particles) in index order, the graph updated after each addition:

    1. candidates are the particles j that are not the tip i and not already in contact with it, whose
       surface gap d - r_i - r_j [m] (minimum image) is at most ``max_gap_fraction`` [1] x min(r_i, r_j);
    2. only candidates in the tip's connected component are kept: the new contact then closes a cycle
       (a candidate in another cluster would only join two trees);
    3. among those, a candidate on the current backbone wins (the tip's whole branch becomes part of
       the backbone's loop structure), else the candidate whose graph distance to the tip is largest
       (the biggest loop), ties broken by the smallest gap, then the smallest index;
    4. a tip with no candidate is left alone.

    The particles do not move: a new pair may have a gap, and a bond built on it starts at that
    length. The returned structure's ``contacts`` are the old ones followed by the new pairs; the
    metadata key ``loop_closing`` holds the rule's parameter, the new pairs and the index of the first
    new contact. ``gap_fraction`` [1] is the tolerance for finding contacts when the structure has none.
    """
    if not max_gap_fraction >= 0:
        raise InputError("close_dead_ends", "max_gap_fraction", f"{max_gap_fraction} is not >= 0", "give a gap fraction >= 0")
    radii = np.asarray(structure.radii, np.float64)
    contacts = structure_contacts(structure, gap_fraction)
    graph = contact_graph(structure.n, contacts)
    backbone = set(np.flatnonzero(dead_ends(structure.n, contacts).backbone).tolist())
    reach = 2.0 * radii.max() * (1.0 + max_gap_fraction) if radii.size else 0.0
    pairs, d = pair_distances(structure.positions, structure.box, structure.periodic, reach)
    ri, rj = radii[pairs[:, 0]], radii[pairs[:, 1]]
    close = d - ri - rj <= max_gap_fraction * np.minimum(ri, rj)
    near: dict[int, list[tuple[int, float]]] = {}
    for (i, j), gap in zip(pairs[close].tolist(), (d - ri - rj)[close].tolist()):
        near.setdefault(i, []).append((j, gap))
        near.setdefault(j, []).append((i, gap))
    added = []
    for tip in sorted(node for node in graph.nodes if graph.degree(node) == 1):
        if graph.degree(tip) != 1:  # became part of a loop by an earlier closing
            continue
        candidates = [(j, gap) for j, gap in near.get(tip, []) if not graph.has_edge(tip, j)]
        if not candidates:
            continue
        hops = nx.single_source_shortest_path_length(graph, tip)
        options = [(j not in backbone, -hops[j], gap, j) for j, gap in candidates if j in hops]
        if not options:
            continue
        target = min(options)[3]
        if target in backbone or not backbone:  # the new cycle shares a node with the backbone: it joins it
            backbone.update(nx.shortest_path(graph, tip, target))
        graph.add_edge(tip, target)
        added.append(sorted((tip, target)))
    new_pairs = np.asarray(added, np.int64).reshape(-1, 2)
    metadata = dict(structure.metadata)
    metadata["loop_closing"] = {"max_gap_fraction": float(max_gap_fraction), "first_new_contact": int(len(contacts)),
                                "pairs": new_pairs.tolist()}
    return dataclasses.replace(structure, contacts=np.concatenate([contacts, new_pairs]), metadata=metadata)
