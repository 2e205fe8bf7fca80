"""Structure -> bonded specimen: which pairs become bonds, where the platens start, the stress area.

The DLCA structure is periodic in its box. The specimen keeps every particle at its wrapped position
in [0, box) and bonds the pairs closer than ``bond_distance_factor*(R_A+R_B)``, and every pair the
structure lists in ``contacts`` (its DLCA merge contacts, loop-closing pairs, ...). A pair that touches
only through a periodic boundary (its minimum-image vector differs from the direct one) is dropped
along z always (the platens cut the specimen there) and along x, y unless the lateral sides are
periodic. Platens start at min(z - r) and max(z + r); the stress area is box_x*box_y (as the YADE peer).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..errors import InputError
from ..record.base import BACKBONE, DEAD_END, UNBONDED
from ..structure.graph import dead_ends, pair_distances
from ..structure.structure import Structure
from .params import Material

LATERAL_MODES = ("free", "periodic")


@dataclasses.dataclass(frozen=True)
class Specimen:
    """A bonded specimen between two platens. Lengths [m], area [m^2]."""

    positions: np.ndarray        # (N,3) [m]
    radii: np.ndarray            # (N,) [m]
    box: np.ndarray              # (3,) [m]
    bonds: np.ndarray            # (B,2) int, i < j
    bond_distance: np.ndarray    # (B,) [m] centre distance at bonding (stress-free reference)
    periodic_xy: bool
    platens_z: tuple[float, float]
    area_m2: float
    main_component: np.ndarray   # (N,) bool: the largest bonded component at the start
    initial_state: np.ndarray    # (N,) int8: BACKBONE / DEAD_END / UNBONDED
    dropped_pairs: int           # bondable pairs dropped because they cross a non-periodic side

    @property
    def n(self) -> int:
        return int(self.radii.shape[0])

    @property
    def height_m(self) -> float:
        return float(self.platens_z[1] - self.platens_z[0])

    @property
    def porosity(self) -> float:
        """1 - solid volume / (area * platen gap) [1] (overlaps neglected)."""
        solid = float(np.sum(4.0 / 3.0 * np.pi * self.radii ** 3))
        return 1.0 - solid / (self.area_m2 * self.height_m)


def bond_components(n: int, bonds: np.ndarray) -> np.ndarray:
    """Component label (N,) of each particle in the graph of ``bonds`` (scipy csgraph)."""
    bonds = np.asarray(bonds, np.int64).reshape(-1, 2)
    graph = coo_matrix((np.ones(len(bonds)), (bonds[:, 0], bonds[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1]


def build_specimen(structure: Structure, material: Material, lateral: str = "free", source: str = "structure") -> Specimen:
    """Bond a structure into a specimen (see the module docstring). ``lateral``: "free" or "periodic"."""
    if lateral not in LATERAL_MODES:
        raise InputError(source, "protocol.lateral", f"{lateral!r} is not one of {list(LATERAL_MODES)}",
                         'write lateral = "free" or "periodic"')
    positions = np.asarray(structure.positions, np.float64).copy()
    radii = np.asarray(structure.radii, np.float64)
    box = np.asarray(structure.box, np.float64)
    periodic = np.array(structure.periodic, bool)
    if structure.n < 2:
        raise InputError(source, "positions", f"holds {structure.n} particle(s)", "give a structure with at least 2 particles")
    if lateral == "periodic" and not (periodic[0] and periodic[1]):
        raise InputError(source, "protocol.lateral", "periodic sides need a structure periodic in x and y",
                         'use lateral = "free" for this structure')
    positions[:, periodic] = np.mod(positions[:, periodic], box[periodic])
    reach = 2.0 * radii.max() * material.bond_distance_factor
    if material.bond_model == "none":
        pairs, distance = np.zeros((0, 2), np.int64), np.zeros(0)
        dropped = 0
    else:
        pairs, distance = pair_distances(positions, box, tuple(periodic), reach)
        close = distance < material.bond_distance_factor * (radii[pairs[:, 0]] + radii[pairs[:, 1]])
        pairs = pairs[close]
        if structure.contacts is not None and len(structure.contacts):  # e.g. loop-closing pairs beyond the factor
            pairs = np.unique(np.vstack([pairs, np.sort(np.asarray(structure.contacts, np.int64), axis=1)]), axis=0)
        direct = positions[pairs[:, 1]] - positions[pairs[:, 0]]
        image = direct.copy()
        image[:, periodic] -= box[periodic] * np.round(image[:, periodic] / box[periodic])
        distance = np.linalg.norm(image, axis=1)
        crosses = np.abs(np.linalg.norm(direct, axis=1) - distance) > 1e-9 * distance
        wrapped_axis = np.abs(direct) > 0.5 * box           # the minimum image wraps along this axis
        crossing_z = crosses & wrapped_axis[:, 2]
        crossing_xy = crosses & (wrapped_axis[:, 0] | wrapped_axis[:, 1])
        drop = crossing_z | (crossing_xy if lateral == "free" else False)
        dropped = int(drop.sum())
        pairs, distance = pairs[~drop], distance[~drop]
    degree = np.bincount(pairs.reshape(-1), minlength=structure.n)
    labels = bond_components(structure.n, pairs)
    sizes = np.bincount(labels)
    main = labels == int(np.argmax(sizes)) if pairs.size else np.zeros(structure.n, bool)
    state = np.full(structure.n, UNBONDED, np.int8)
    if pairs.size:
        outside = dead_ends(structure.n, pairs).outside_backbone
        state[degree > 0] = np.where(outside[degree > 0], DEAD_END, BACKBONE)
    bottom = float(np.min(positions[:, 2] - radii))
    top = float(np.max(positions[:, 2] + radii))
    return Specimen(positions=positions, radii=radii, box=box, bonds=pairs.astype(np.int64), bond_distance=distance,
                    periodic_xy=lateral == "periodic", platens_z=(bottom, top), area_m2=float(box[0] * box[1]),
                    main_component=main, initial_state=state, dropped_pairs=dropped)


def make_specimen(positions, radii, bonds=None, box=None, platens_z=None, periodic_xy: bool = False,
                  bond_distance=None) -> Specimen:
    """A specimen from plain arrays (hand-built lattices, clusters, tests). Lengths [m].

    ``bonds`` (B,2) pairs (default none); ``bond_distance`` (B,) stress-free lengths [m] (default:
    the current minimum-image distances); ``box`` (3,) [m] (default: the bounding box); platens at
    ``platens_z`` (default: min(z - r), max(z + r))."""
    positions = np.asarray(positions, np.float64).reshape(-1, 3)
    radii = np.asarray(radii, np.float64).reshape(-1)
    n = len(radii)
    bonds = np.sort(np.asarray(bonds if bonds is not None else np.zeros((0, 2)), np.int64).reshape(-1, 2), axis=1)
    if box is None:
        box = (positions + radii[:, None]).max(axis=0) - np.minimum((positions - radii[:, None]).min(axis=0), 0.0)
    box = np.asarray(box, np.float64)
    if bond_distance is None:
        d = positions[bonds[:, 1]] - positions[bonds[:, 0]]
        if periodic_xy:
            d[:, :2] -= box[:2] * np.round(d[:, :2] / box[:2])
        bond_distance = np.linalg.norm(d, axis=1)
    if platens_z is None:
        platens_z = (float(np.min(positions[:, 2] - radii)), float(np.max(positions[:, 2] + radii)))
    degree = np.bincount(bonds.reshape(-1), minlength=n)
    labels = bond_components(n, bonds)
    main = labels == int(np.argmax(np.bincount(labels))) if bonds.size else np.zeros(n, bool)
    state = np.where(degree > 0, BACKBONE, UNBONDED).astype(np.int8)
    return Specimen(positions=positions, radii=radii, box=box, bonds=bonds,
                    bond_distance=np.asarray(bond_distance, np.float64), periodic_xy=bool(periodic_xy),
                    platens_z=(float(platens_z[0]), float(platens_z[1])), area_m2=float(box[0] * box[1]),
                    main_component=main, initial_state=state, dropped_pairs=0)
