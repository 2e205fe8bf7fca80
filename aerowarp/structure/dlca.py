"""Off-lattice diffusion-limited cluster-cluster aggregation (DLCA) in a periodic box (thesis §5.2).

The host draws the radii and places the spheres, then drives the random walk whose every sweep runs
as warp kernels (``dlca_kernels``): select the clusters that move, resolve conflicts between moving
clusters, cut each move at its first contact (swept spheres, periodic minimum image), translate,
and record the new contacts. Merges (union by size, unwrapped coordinates, radius of gyration) are
booked on the host from the few contact records of a sweep.

Conventions (stated because they shape the structure):

* Walk: one sweep offers every cluster one rigid step of length Delta (``step_length_m``) in a
  direction uniform on the sphere; no rotation. A cluster of ``s`` particles takes it with
  probability ``(s / s_min) ** alpha`` where ``s_min`` is the current smallest cluster size, so the
  smallest cluster always moves and diffusivity scales as ``s ** alpha`` (Table 6: alpha = -0.55).
* Collision: a move stops at the first contact along its path; touching clusters (gap at most
  ``contact_gap_fraction`` x the smaller radius) stick and merge. Particles never overlap.
* Parallel moves: clusters selected in a sweep move in rounds. In a round a candidate moves unless
  a higher-priority candidate (random per sweep) has a particle within r_i + r_j + 2 Delta of one of
  its particles; blocked candidates try again in the next round against the new positions, and a
  candidate touched by a mover joins it and skips the sweep. This is exactly a sequential sweep in
  a random order (priority order among neighbours), so no mobility bias is introduced; the only
  difference from a one-by-one sweep is that the order is random per neighbourhood.
* Stop: one cluster left (``one_cluster``), or, when ``stop = "gelation"``, the first contact
  inside a cluster whose minimum-image vector disagrees with the cluster's unwrapped coordinates
  (the cluster wraps around the periodic box: non-zero winding), or ``max_sweeps``.
"""

from __future__ import annotations

import functools
import math
import sys

import numpy as np
from ..warp_setup import wp
from scipy.spatial import cKDTree

from ..config import replace, to_table
from ..errors import InputError
from . import dlca_kernels as K
from .params import DLCAParams
from .structure import Structure


MAX_PLACEABLE_FRACTION = 0.45  # random sequential addition jams near 0.38 (monodisperse); polydisperse a bit higher
TOUCH_TOLERANCE_MIN = 1.0e-6  # merge contacts are found with at least this gap tolerance [1 x smaller radius]


# ------------------------------------------------------------------------------ initial state ---

def draw_radii(rng: np.random.Generator, params: DLCAParams, source: str = "[structure]") -> np.ndarray:
    """N radii [m] from the Gaussian (radius_mean_m, radius_std_m); draws below radius_min_m are redrawn."""
    radii = rng.normal(params.radius_mean_m, params.radius_std_m, params.particles)
    for _ in range(10_000):
        low = radii < params.radius_min_m
        if not low.any():
            return radii
        radii[low] = rng.normal(params.radius_mean_m, params.radius_std_m, int(low.sum()))
    raise InputError(source, "structure.radius_min_m", "leaves almost no radius of the distribution",
                     "make radius_min_m smaller than radius_mean_m")


def _minimum_image(d: np.ndarray, box: np.ndarray) -> np.ndarray:
    return d - box * np.floor(d / box + 0.5)


def _wrap(x: np.ndarray, box: np.ndarray) -> np.ndarray:
    x = x - box * np.floor(x / box)
    return np.where(x >= box, 0.0, x)


def place_in_largest_void(rng: np.random.Generator, positions: np.ndarray, radii: np.ndarray, placed: np.ndarray,
                          waiting: np.ndarray, box: np.ndarray, gap_fraction: float, points_per_axis: int = 48) -> int | None:
    """Put the largest of the ``waiting`` spheres that fits at the point of a jittered grid (``points_per_axis``^3
    over the periodic box [m]) farthest from every placed sphere's surface; its index (``positions`` updated),
    or None when none fits.

    Random trials find the last free pockets of a box filled near the random-packing limit with
    probability ~ their volume; the grid finds them by their clearance (the 16 nearest centres, then an
    exact check of the chosen point against every sphere in reach)."""
    tree = cKDTree(positions[placed], boxsize=box)
    k = min(16, placed.size)

    def clearance(points):
        distance, nearest = tree.query(points, k=k)
        return np.min(distance.reshape(len(points), k) - radii[placed][nearest.reshape(len(points), k)], axis=1)

    spacing = box / points_per_axis
    axes = [(np.arange(points_per_axis) + rng.random()) * step for step in spacing]
    grid = _wrap(np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3), box)
    coarse = clearance(grid)
    # refine around the 32 best grid points on a finer local grid (8^3 points over +- one spacing)
    local = np.stack(np.meshgrid(*[np.linspace(-1.0, 1.0, 8)] * 3, indexing="ij"), axis=-1).reshape(-1, 3) * spacing
    fine = _wrap((grid[np.argsort(-coarse)[:32], None, :] + local[None]).reshape(-1, 3), box)
    best = fine[int(np.argmax(clearance(fine)))]
    around = tree.query_ball_point(best, 2.0 * radii.max() * (1.0 + gap_fraction))
    others = radii[placed][around]
    centre_gaps = np.linalg.norm(_minimum_image(positions[placed][around] - best, box), axis=1) - others
    for sphere in waiting[np.argsort(-radii[waiting], kind="stable")]:
        r = radii[sphere]
        if np.all(centre_gaps - r > gap_fraction * np.minimum(r, others)):
            positions[sphere] = best
            return int(sphere)
    return None


def place_spheres(rng: np.random.Generator, radii: np.ndarray, box: np.ndarray, source: str,
                  gap_fraction: float = 0.0, trials: int = 16, trial_budget: int | None = None,
                  max_idle_rounds: int = 80) -> np.ndarray:
    """Random non-overlapping positions [m] in the periodic box (batched random sequential addition).

    Largest spheres first, in batches of N/16; each round offers every waiting sphere uniform
    positions (at least ``trials``; ``trial_budget`` positions per round, default 16 per batch
    member, are shared by the spheres still waiting, at most 4096 each, so stragglers get more), keeps
    the first that keeps a gap > ``gap_fraction`` x the smaller radius to every placed sphere
    (periodic cKDTree), then drops the later of any two newly placed spheres that come that close.
    So no two spheres start in contact. Near the random-packing limit the last spheres may find no
    pocket in ``max_idle_rounds`` rounds: the placement then starts again (same generator, going on)
    and, once at most ``N / STRAGGLER_DIVISOR`` spheres wait, puts one that waited ``VOID_SEARCH_AFTER``
    rounds into the largest void (:func:`place_in_largest_void`); a placement that never stalls is unchanged. Raises InputError on
    ``structure.particles`` when that stalls too.
    """
    attempt = functools.partial(_random_sequential_addition, rng, radii, box, source, gap_fraction, trials, trial_budget,
                                max_idle_rounds)
    try:
        return attempt(void_after=None)
    except PlacementStalled:
        try:
            return attempt(void_after=VOID_SEARCH_AFTER)
        except PlacementStalled as stalled:
            raise stalled.error from None


VOID_SEARCH_AFTER = 3
"""Idle rounds after which the second placement attempt puts a waiting sphere into the largest void."""
STRAGGLER_DIVISOR = 10
"""The void search serves stragglers only: at most N/10 (or 4) spheres left; more means the box is too full."""


class PlacementStalled(Exception):
    """Random sequential addition placed nothing for too many rounds; ``error`` is the user-facing InputError."""

    def __init__(self, error: InputError):
        super().__init__(str(error))
        self.error = error


def _random_sequential_addition(rng, radii, box, source, gap_fraction, trials, trial_budget, max_idle_rounds,
                                void_after: int | None) -> np.ndarray:
    """One placement attempt (see :func:`place_spheres`); ``void_after``: idle rounds before a void search, None: never."""
    n = radii.size
    fraction = float(np.sum(4.0 / 3.0 * np.pi * radii ** 3) / np.prod(box))
    fix = "use fewer particles, smaller radii or a larger box_m"
    if fraction > MAX_PLACEABLE_FRACTION:
        raise InputError(source, "structure.particles",
                         f"{n} spheres fill {100 * fraction:.1f} % of the box; random placement cannot exceed "
                         f"~{100 * MAX_PLACEABLE_FRACTION:.0f} %", fix)
    positions = np.zeros((n, 3))
    placed = np.empty(0, dtype=np.int64)
    queue = np.argsort(-radii, kind="stable")
    batch = max(32, n // 16)
    trial_budget = trial_budget or trials * batch
    idle = 0
    while queue.size:
        candidates, rest = queue[:batch], queue[batch:]
        each = int(np.clip(trial_budget // candidates.size, trials, 4096))
        tries = _wrap(rng.random((candidates.size, each, 3)) * box, box)
        free = np.ones((candidates.size, each), bool)
        if placed.size:
            placed_tree = cKDTree(positions[placed], boxsize=box)
            trial_tree = cKDTree(tries.reshape(-1, 3), boxsize=box)
            reach = (radii[candidates].max() + radii[placed].max()) * (1.0 + gap_fraction)
            near = trial_tree.sparse_distance_matrix(placed_tree, reach, output_type="ndarray")
            r_trial, r_placed = np.repeat(radii[candidates], each)[near["i"]], radii[placed][near["j"]]
            overlap = near["v"] <= r_trial + r_placed + gap_fraction * np.minimum(r_trial, r_placed)
            free.reshape(-1)[near["i"][overlap]] = False
        found = free.any(axis=1)
        chosen = candidates[found]
        chosen_pos = tries[found, free[found].argmax(axis=1)]
        keep = np.ones(chosen.size, bool)
        if chosen.size > 1:
            pairs = cKDTree(chosen_pos, boxsize=box).query_pairs(2.0 * radii[chosen].max() * (1.0 + gap_fraction),
                                                                 output_type="ndarray")
            if pairs.size:
                dist = np.linalg.norm(_minimum_image(chosen_pos[pairs[:, 1]] - chosen_pos[pairs[:, 0]], box), axis=1)
                r_a, r_b = radii[chosen[pairs[:, 0]]], radii[chosen[pairs[:, 1]]]
                for a, b in pairs[dist <= r_a + r_b + gap_fraction * np.minimum(r_a, r_b)]:
                    if keep[a]:
                        keep[b] = False
        positions[chosen[keep]] = chosen_pos[keep]
        placed = np.concatenate([placed, chosen[keep]])
        waiting = np.concatenate([candidates[~found], chosen[~keep]])
        queue = np.concatenate([candidates[np.isin(candidates, waiting)], rest])
        idle = 0 if keep.any() else idle + 1
        if void_after is not None and idle >= void_after and 0 < queue.size <= max(4, n // STRAGGLER_DIVISOR):
            sphere = place_in_largest_void(rng, positions, radii, placed, queue, box, gap_fraction)
            if sphere is not None:
                placed = np.append(placed, sphere)
                queue, idle = queue[queue != sphere], 0
        if idle > max_idle_rounds:
            raise PlacementStalled(InputError(
                source, "structure.particles", f"random placement of {n} non-overlapping spheres ({100 * fraction:.1f} % "
                f"of the box) stalled with {queue.size} left after {max_idle_rounds} rounds without progress", fix))
    return positions


def interaction_reach(radii: np.ndarray, params: DLCAParams) -> float:
    """Largest centre distance [m] a sweep looks at: conflicts (2 r_max + 2 Delta) or contacts."""
    tol = max(params.contact_gap_fraction, TOUCH_TOLERANCE_MIN)
    r_max = float(radii.max())
    return max(2 * r_max + 2 * params.step_length_m, 2 * r_max * (1 + tol))


def check_box(radii: np.ndarray, box: np.ndarray, params: DLCAParams, source: str) -> None:
    """Refuse a box edge not larger than twice the reach: a pair would then meet through two images."""
    reach = interaction_reach(radii, params)
    if np.any(box <= 2.0 * reach):
        raise InputError(source, "structure.box_m",
                         f"an edge of {box.min():.3g} m is not larger than twice the interaction reach "
                         f"2 (2 r_max + 2 Delta) = {2 * reach:.3g} m, so periodic images would interact twice",
                         "use a larger box_m, or a smaller step_length_m or radii")


# ------------------------------------------------------------------------------------- walk ---

class _Walk:
    """Device state of the random walk plus the host's cluster bookkeeping.

    Kernel launches are recorded once and replayed (``wp.Launch``), only their dimension and the
    sweep's seed change. The hash grid is rebuilt every ``rebuild_every`` sweeps; queries carry a
    margin of ``rebuild_every`` steps for the particles that moved since.
    """

    def __init__(self, positions, radii, box, params: DLCAParams, device, rng,
                 rebuild_every: int = 1, cells_per_reach: float = 1.0):
        self.params = params
        self.device = d = wp.get_device(device)
        self.rng = rng
        self.box = np.asarray(box, np.float64)
        self.n = n = radii.size
        step = params.step_length_m
        self.tol = tol = max(params.contact_gap_fraction, TOUCH_TOLERANCE_MIN)
        r_max, r_mean = float(radii.max()), float(radii.mean())
        self.rebuild_every = rebuild_every
        margin = rebuild_every * step
        # cell width: a fraction of a typical particle's conflict reach (r_mean + r_max + 2 Delta + margin)
        cell = (r_mean + r_max + 2 * step + margin) / cells_per_reach
        cells = np.maximum(1, np.floor(self.box / cell)).astype(int)
        scale = cells / self.box
        scale_max = float(scale.max())
        box_vec = wp.vec3d(*self.box)

        self.pos = wp.array(positions, dtype=wp.vec3d, device=d)
        self.upos = wp.array(positions, dtype=wp.vec3d, device=d)
        self.radii = wp.array(radii, dtype=wp.float64, device=d)
        self.root = wp.array(np.arange(n), dtype=int, device=d)
        self.size = wp.ones(n, dtype=int, device=d)
        state = wp.zeros(n, dtype=int, device=d)
        steps = wp.zeros(n, dtype=wp.vec3d, device=d)
        priority = wp.zeros(n, dtype=int, device=d)
        deferred = wp.zeros(n, dtype=int, device=d)
        cut = wp.ones(n, dtype=wp.float64, device=d)
        hit = wp.zeros(n, dtype=int, device=d)
        movers = wp.zeros(n, dtype=int, device=d)
        self.counters = wp.zeros(3, dtype=int, device=d)  # movers, candidates left, contact records
        self.capacity = 32 * n + 1024
        self.pairs = wp.zeros(self.capacity, dtype=wp.vec2i, device=d)
        self.separations = wp.zeros(self.capacity, dtype=wp.vec3d, device=d)
        self.scaled = wp.zeros(n, dtype=wp.vec3d, device=d)
        self.grid = wp.HashGrid(int(cells[0]), int(cells[1]), int(cells[2]), device=d, dtype=wp.float64)

        def grid_args(pad):
            return [self.grid.id, wp.vec3d(*scale), scale_max, pad, box_vec, self.pos, self.radii, self.root, state]

        def record(kernel, inputs, dim=n):
            return wp.launch(kernel, dim, inputs=inputs, device=d, record_cmd=True)

        count, left, records = self.counters[0:1], self.counters[1:2], self.counters[2:3]
        self._left = left
        self._scale = record(K.scale_points, [self.pos, wp.vec3d(*scale), self.scaled])
        self._select = record(K.select_clusters, [self.root, self.size, 1, params.mobility_exponent, 0, step,
                                                  state, steps, priority, movers, count])
        self._round = [
            record(K.find_conflicts, [*grid_args(r_max + 2 * step + margin), priority, step, movers, deferred]),
            record(K.activate_clusters, [self.root, movers, state, deferred, cut]),
            record(K.cut_moves, [*grid_args(r_max + step + margin), steps, movers, cut]),
            record(K.apply_moves, [box_vec, self.root, state, steps, cut, movers, self.pos, self.upos]),
            record(K.find_touches, [*grid_args(r_max * (1 + tol) + margin), tol, movers, hit, self.pairs,
                                    self.separations, records]),
            record(K.finish_round, [self.root, movers, state, hit, left]),
        ]

        # host bookkeeping: quick-find with union by size (each particle knows its root); per cluster
        # the first and second moments of the unwrapped members relative to the root particle
        self.root_host = np.arange(n)
        self.members: dict[int, list[int]] = {i: [i] for i in range(n)}
        self.size_host = np.ones(n, dtype=np.int64)
        self.moment1 = np.zeros((n, 3))
        self.moment2 = np.zeros(n)
        self.size_count = np.zeros(n + 1, dtype=np.int64)
        self.size_count[1] = n
        self.min_size = 1
        self.pending = np.zeros((n, 3))
        self.history: list[tuple[int, float]] = []
        self.merge_contacts: list[tuple[int, int]] = []
        self.clusters = n
        self.sweeps = 0
        self.rounds = 0
        self.moved_particles = 0
        self.winding_sweep: int | None = None
        self._seeds = np.empty(0, dtype=np.int64)

    def _sweep_seed(self) -> int:
        if self._seeds.size == 0:
            self._seeds = self.rng.integers(0, 2 ** 31 - 1, size=4096)
        seed, self._seeds = int(self._seeds[0]), self._seeds[1:]
        return seed

    def sweep(self) -> int:
        """One sweep of the walk; returns the number of merges it made."""
        if self.sweeps % self.rebuild_every == 0:
            self._scale.launch()
            self.grid.build(self.scaled, 1.0)
        self.sweeps += 1
        self.counters.zero_()
        self._select.set_param_at_index(2, self.min_size)
        self._select.set_param_at_index(4, self._sweep_seed())
        self._select.launch()
        movers = int(self.counters.numpy()[0])
        self.moved_particles += movers
        for launch in self._round:
            launch.set_dim(movers)
        while movers:
            self.rounds += 1
            for launch in self._round:
                launch.launch()
            if self.counters.numpy()[1] == 0:
                break
            self._left.zero_()
        records = int(self.counters.numpy()[2])
        if records > self.capacity:
            raise RuntimeError(f"DLCA contact buffer overflow ({records} > {self.capacity})")
        return self._merge(records) if records else 0

    def _merge(self, records: int) -> int:
        """Book the sweep's contacts: union by size, lattice shift of the absorbed cluster, Rg, winding."""
        pairs = self.pairs[:records].numpy().astype(np.int64)
        seps = self.separations[:records].numpy()
        order = np.lexsort((pairs[:, 1], pairs[:, 0]))  # the atomic append order is not deterministic on GPUs
        upos = self.upos.numpy()
        absorbed, merges = [], 0
        for (i, j), sep in zip(pairs[order], seps[order]):
            ri, rj = self.root_host[i], self.root_host[j]
            lattice = np.rint(((upos[i] + self.pending[i]) + sep - (upos[j] + self.pending[j])) / self.box)
            if ri == rj:
                if lattice.any() and self.winding_sweep is None:
                    self.winding_sweep = self.sweeps
                continue
            self.merge_contacts.append((min(i, j), max(i, j)))
            big, small = (ri, rj) if (self.size_host[ri], rj) >= (self.size_host[rj], ri) else (rj, ri)
            moved = np.array(self.members[small])
            if lattice.any():
                self.pending[moved] += lattice * self.box * (1.0 if small == rj else -1.0)
            # moments of the union about the big root: v = (shifted) small root - big root
            v = (upos[small] + self.pending[small]) - (upos[big] + self.pending[big])
            n_big, n_small = self.size_host[big], self.size_host[small]
            m1s = self.moment1[small]
            self.moment2[big] += self.moment2[small] + 2.0 * float(v @ m1s) + n_small * float(v @ v)
            self.moment1[big] += m1s + n_small * v
            self.root_host[moved] = big
            self.members[big].extend(self.members.pop(small))
            self.size_count[n_big] -= 1
            self.size_count[n_small] -= 1
            n = n_big + n_small
            self.size_host[big] = n
            self.size_count[n] += 1
            absorbed.append(moved)
            merges += 1
            centroid = self.moment1[big] / n
            rg2 = self.moment2[big] / n - float(centroid @ centroid)
            self.history.append((int(n), math.sqrt(max(rg2, 0.0))))
        if merges:
            self.clusters -= merges
            while self.size_count[self.min_size] == 0:
                self.min_size += 1
            idx = np.unique(np.concatenate(absorbed))
            roots = np.unique(self.root_host[idx])
            d = self.device
            wp.launch(K.relabel_particles, idx.size,
                      inputs=[wp.array(idx, dtype=int, device=d), wp.array(self.root_host[idx], dtype=int, device=d),
                              wp.array(self.pending[idx], dtype=wp.vec3d, device=d), self.root, self.upos], device=d)
            wp.launch(K.set_sizes, roots.size, inputs=[wp.array(roots, dtype=int, device=d),
                                                       wp.array(self.size_host[roots], dtype=int, device=d), self.size],
                      device=d)
            self.pending[idx] = 0.0
        return merges


# ---------------------------------------------------------------------------------- contacts ---

def touching_pairs(positions, radii, box, gap_fraction: float) -> tuple[np.ndarray, float]:
    """All pairs (i<j) with gap <= gap_fraction x smaller radius (periodic), and the smallest gap [1 x smaller r]."""
    tree = cKDTree(positions, boxsize=box)
    pairs = tree.query_pairs(2.0 * radii.max() * (1.0 + gap_fraction), output_type="ndarray")
    if pairs.size == 0:
        return np.empty((0, 2), np.int64), math.inf
    dist = np.linalg.norm(_minimum_image(positions[pairs[:, 1]] - positions[pairs[:, 0]], box), axis=1)
    smaller = np.minimum(radii[pairs[:, 0]], radii[pairs[:, 1]])
    gap = (dist - radii[pairs[:, 0]] - radii[pairs[:, 1]]) / smaller
    return pairs[gap <= gap_fraction].astype(np.int64), float(gap.min())


# ------------------------------------------------------------------------------- public API ---

def generate_dlca(params: DLCAParams, device: str | None = None, progress: bool = False, *,
                  source: str = "[structure]") -> Structure:
    """Grow a DLCA aggregate (thesis §5.2, Table 6) in the periodic box ``params.box_m`` [m].

    Returns a :class:`Structure` with wrapped positions [m], radii [m], contacts (merge contacts and
    every pair with gap <= ``contact_gap_fraction`` x the smaller radius, each once, i<j), cluster
    labels, the merge history (size [particles], radius of gyration [m] of each cluster formed,
    from unwrapped centres, unweighted) and metadata (parameters, seed, sweeps, stop reason,
    realised volume fraction). ``source`` names the input (scene file) in error messages. The same
    seed gives the same structure on the CPU. See the module docstring for the walk's conventions.
    """
    params = _validated(params, source)
    rng = np.random.Generator(np.random.PCG64(params.seed))
    box = np.asarray(params.box_m, np.float64)
    radii = draw_radii(rng, params, source)
    check_box(radii, box, params, source)
    positions = place_spheres(rng, radii, box, source, max(params.contact_gap_fraction, TOUCH_TOLERANCE_MIN))
    walk = _Walk(positions, radii, box, params, device, rng)
    stop_reason = _run(walk, progress)

    positions = walk.pos.numpy().astype(np.float64, copy=True)
    unwrapped = walk.upos.numpy().astype(np.float64, copy=True)
    near, min_gap = touching_pairs(positions, radii, box, params.contact_gap_fraction)
    merged = np.asarray(walk.merge_contacts, np.int64).reshape(-1, 2)
    contacts = np.unique(np.concatenate([near, merged]), axis=0) if (near.size or merged.size) else near
    _, labels = np.unique(walk.root_host, return_inverse=True)
    sep = _minimum_image(positions[contacts[:, 1]] - positions[contacts[:, 0]], box)
    winding = np.rint((unwrapped[contacts[:, 0]] + sep - unwrapped[contacts[:, 1]]) / box).any(axis=1)
    volume_fraction = float(np.sum(4.0 / 3.0 * np.pi * radii ** 3) / np.prod(box))
    metadata = dict(
        generator="aerowarp.structure.dlca (off-lattice DLCA, thesis §5.2)",
        params=to_table(params), seed=params.seed, sweeps=walk.sweeps, rounds=walk.rounds,
        moved_particle_steps=walk.moved_particles, stop_reason=stop_reason, clusters=int(walk.clusters),
        volume_fraction=volume_fraction, porosity=1.0 - volume_fraction,
        volume_fraction_note="sum of sphere volumes / box volume (no overlaps, so this is exact)",
        min_gap_fraction=min_gap if math.isfinite(min_gap) else None, winding_contacts=int(winding.sum()), first_winding_sweep=walk.winding_sweep,
        mobility="a cluster of s particles moves with probability (s/s_min)**alpha per sweep",
        device=str(walk.device), warp_version=wp.__version__,
    )
    if progress:
        print(f"DLCA: {walk.n} particles, {walk.sweeps} sweeps, stop: {stop_reason}, {walk.clusters} cluster(s), "
              f"{len(contacts)} contacts, solid fraction {100 * volume_fraction:.2f} %", file=sys.stderr)
    return Structure(positions=positions, radii=radii, box=box, contacts=contacts, cluster=labels.astype(np.int64),
                     periodic=(True, True, True), metadata=metadata,
                     merge_history=np.asarray(walk.history, np.float64).reshape(-1, 2))


def _validated(params: DLCAParams, source: str) -> DLCAParams:
    """The same checks as reading a scene: a hand-built DLCAParams is refused with the same errors."""
    if not isinstance(params, DLCAParams):
        raise TypeError(f"generate_dlca expects DLCAParams, got {type(params).__name__}")
    return replace(params, source, "structure")


def _run(walk: _Walk, progress: bool) -> str:
    from tqdm import tqdm

    with tqdm(total=walk.n - 1, desc="DLCA merges", unit="merge", file=sys.stderr, disable=not progress,
              dynamic_ncols=True) as bar:
        while True:
            if walk.params.stop == "gelation" and walk.winding_sweep is not None:
                return "gelation"  # checked first: the last merge may also close the first wrapping loop
            if walk.clusters == 1:
                return "one_cluster"
            if walk.sweeps >= walk.params.max_sweeps:
                return "max_sweeps"
            merges = walk.sweep()
            if merges:
                bar.update(merges)
                bar.set_postfix(clusters=walk.clusters, sweep=walk.sweeps, refresh=False)


__all__ = ["generate_dlca", "draw_radii", "place_spheres", "check_box", "interaction_reach", "touching_pairs"]
