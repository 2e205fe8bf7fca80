"""Contact candidates: a ``wp.HashGrid`` feeds a half Verlet list with a skin.

Each particle a keeps the partners b > a closer than R_a + R_b + skin, bonded partners excluded
(their contact is handled by the bond kernel). The list is rebuilt when some particle has moved
more than half the skin since the last build (the integrator raises a flag). The shear-force and
rolling-moment history of a pair is carried over from the old list to the new one.

With periodic lateral sides the grid's cell width divides the box exactly, so the grid's own
modular cell hashing wraps the queries around the box; distances are minimum-image vectors.
"""

from __future__ import annotations

import math

import numpy as np
from ..warp_setup import wp

from ..errors import InputError
from .kernels import LawParams
from .laws import min_image


f64 = wp.float64
vec3d = wp.vec3d


@wp.kernel
def build_half_list(grid: wp.uint64, x: wp.array(dtype=vec3d), radius: wp.array(dtype=f64), radius_max: f64, skin: f64,
                    partner_start: wp.array(dtype=wp.int32), partners: wp.array(dtype=wp.int32), capacity: int,
                    neighbours: wp.array(dtype=wp.int32), neighbour_count: wp.array(dtype=wp.int32),
                    needed: wp.array(dtype=wp.int32), old_neighbours: wp.array(dtype=wp.int32),
                    old_count: wp.array(dtype=wp.int32), old_capacity: int, old_fs: wp.array(dtype=vec3d),
                    old_mr: wp.array(dtype=vec3d), new_fs: wp.array(dtype=vec3d), new_mr: wp.array(dtype=vec3d),
                    x_built: wp.array(dtype=vec3d), p: LawParams):
    """Half list of particle a (partners b > a, unbonded, within R_a + R_b + skin), with history."""
    a = wp.tid()
    xa = x[a]
    ra = radius[a]
    x_built[a] = xa
    count = int(0)
    query = wp.hash_grid_query(grid, xa, ra + radius_max + skin)
    for b in query:
        if b <= a:
            continue
        d = min_image(x[b] - xa, p.box, p.periodic_xy)
        reach = ra + radius[b] + skin
        if wp.dot(d, d) >= reach * reach:
            continue
        bonded = int(0)
        for q in range(partner_start[a], partner_start[a + 1]):
            if partners[q] == b:
                bonded = 1
        if bonded != 0:
            continue
        if count < capacity:
            slot = a * capacity + count
            neighbours[slot] = b
            fs = vec3d()
            mr = vec3d()
            for s in range(old_count[a]):
                if old_neighbours[a * old_capacity + s] == b:
                    fs = old_fs[a * old_capacity + s]
                    mr = old_mr[a * old_capacity + s]
            new_fs[slot] = fs
            new_mr[slot] = mr
        count += 1
    needed[a] = count
    neighbour_count[a] = wp.min(count, capacity)


def _cells(length_m: float, cell_m: float) -> int:
    """Grid cells along an axis: the specimen's extent plus a margin (positions outside alias
    harmlessly through the grid's modular hashing); few cells keep each rebuild cheap."""
    return int(min(128, max(3, math.ceil(length_m / cell_m) + 2)))


class VerletList:
    """The half Verlet list and its hash grid; ``arrays()`` are what the contact kernel reads."""

    def __init__(self, n: int, radii: np.ndarray, bonds: np.ndarray, skin_m: float, box_m, periodic_xy: bool,
                 device, capacity: int = 16):
        self.n = int(n)
        self.device = device
        self.skin = float(skin_m)
        self.radius_max = float(np.max(radii)) if n else 0.0
        cutoff = 2.0 * self.radius_max + self.skin
        if periodic_xy:
            cells_x = max(1, int(math.floor(box_m[0] / cutoff)))
            cell = box_m[0] / cells_x
            cells_y = box_m[1] / cell
            if cells_x < 3 or abs(cells_y - round(cells_y)) > 1e-9 * cells_y or round(cells_y) < 3:
                raise InputError("protocol.lateral", None,
                                 f"periodic sides need box_x and box_y to be whole multiples (>= 3) of the cell width "
                                 f"{cell:.3g} m (box {box_m[0]:.3g} x {box_m[1]:.3g} m)",
                                 "use a square lateral box at least 3x the largest particle diameter, or lateral = \"free\"")
            dims = (cells_x, int(round(cells_y)), _cells(box_m[2], cell))
        else:
            cell = cutoff
            dims = tuple(_cells(length, cell) for length in box_m)
        self.cell_width = cell
        self.grid = wp.HashGrid(*dims, device=device, dtype=wp.float64)
        # bond partners, both directions, as CSR
        pairs = np.asarray(bonds, np.int64).reshape(-1, 2)
        both = np.concatenate([pairs, pairs[:, ::-1]]) if pairs.size else np.zeros((0, 2), np.int64)
        order = np.lexsort((both[:, 1], both[:, 0])) if both.size else np.zeros(0, np.int64)
        both = both[order]
        start = np.searchsorted(both[:, 0], np.arange(self.n + 1)).astype(np.int32) if both.size else np.zeros(self.n + 1, np.int32)
        self.partner_start = wp.array(start, dtype=wp.int32, device=device)
        self.partners = wp.array(both[:, 1].astype(np.int32) if both.size else np.zeros(1, np.int32), dtype=wp.int32, device=device)
        self.needed = wp.zeros(self.n, dtype=wp.int32, device=device)
        self.x_built = wp.zeros(self.n, dtype=vec3d, device=device)
        self.capacity = int(capacity)
        size = max(1, self.n * self.capacity)
        self.neighbours = wp.zeros(size, dtype=wp.int32, device=device)
        self.count = wp.zeros(self.n, dtype=wp.int32, device=device)
        self.fs = wp.zeros(size, dtype=vec3d, device=device)
        self.mr = wp.zeros(size, dtype=vec3d, device=device)
        self.builds = 0

    def build(self, x: wp.array, radius: wp.array, params: LawParams) -> None:
        """Rebuild the list from the positions ``x`` [m], carrying each pair's history over.

        If a particle has more candidates than slots, the slots grow and the build is repeated."""
        self.grid.build(x, self.cell_width)
        old = (self.neighbours, self.count, self.capacity, self.fs, self.mr)
        capacity = self.capacity
        while True:
            size = max(1, self.n * capacity)
            neighbours = wp.empty(size, dtype=wp.int32, device=self.device)
            count = wp.empty(self.n, dtype=wp.int32, device=self.device)
            fs = wp.empty(size, dtype=vec3d, device=self.device)
            mr = wp.empty(size, dtype=vec3d, device=self.device)
            wp.launch(build_half_list, dim=self.n, device=self.device,
                      inputs=[self.grid.id, x, radius, self.radius_max, self.skin, self.partner_start, self.partners,
                              capacity, neighbours, count, self.needed, old[0], old[1], old[2], old[3], old[4],
                              fs, mr, self.x_built, params])
            most = int(self.needed.numpy().max()) if self.n else 0
            if most <= capacity:
                break
            capacity = max(most + 8, 2 * capacity)
        self.neighbours, self.count, self.capacity, self.fs, self.mr = neighbours, count, capacity, fs, mr
        self.builds += 1
