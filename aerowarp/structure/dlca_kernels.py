"""Warp kernels of the DLCA random walk: cluster selection, conflicts, swept-sphere cuts, moves, contacts.

Positions are SI metres in float64. The box is periodic on every axis; the neighbour search is a
``wp.HashGrid`` built over *scaled* coordinates ``g = x * n / L`` (``n`` cells per axis, cell width 1),
so that the grid's cell hashing (modulo ``n``) is exactly the periodic image of the box whatever the
box's aspect ratio. A grid built at old positions stays valid for queries as long as the query radius
carries a margin of the largest displacement since the build (the grid only stores point ids).
Each query's radius is that particle's own reach, (r_i + pad) * scale_max, where the host's ``pad``
is the largest partner radius plus the kernel's range (2 Delta, Delta or the gap tolerance) plus
the margin, and ``scale_max`` the largest of n / L.

Per-cluster arrays are indexed by the cluster's *root* particle (any member's ``root[i]``). Cluster
states during one sweep: 0 not selected, 1 candidate (selected, not yet moved), 2 moving in this
round, 3 done (moved, or absorbed by a mover this sweep).
"""

from __future__ import annotations

from ..warp_setup import wp


NOT_SELECTED = wp.constant(0)
CANDIDATE = wp.constant(1)
ACTIVE = wp.constant(2)
DONE = wp.constant(3)


# ----------------------------------------------------------------------------------------- laws ---

@wp.func
def minimum_image(d: wp.vec3d, box: wp.vec3d) -> wp.vec3d:
    """Periodic minimum-image of the separation ``d`` [m] in a box with edges ``box`` [m]."""
    return wp.vec3d(d[0] - box[0] * wp.floor(d[0] / box[0] + wp.float64(0.5)),
                    d[1] - box[1] * wp.floor(d[1] / box[1] + wp.float64(0.5)),
                    d[2] - box[2] * wp.floor(d[2] / box[2] + wp.float64(0.5)))


@wp.func
def wrap_coordinate(x: wp.float64, length: wp.float64) -> wp.float64:
    """``x`` [m] folded into [0, length)."""
    y = x - length * wp.floor(x / length)
    if y >= length:
        y = y - length
    if y < wp.float64(0.0):
        y = wp.float64(0.0)
    return y


@wp.func
def wrap_position(x: wp.vec3d, box: wp.vec3d) -> wp.vec3d:
    """Position ``x`` [m] folded into the box [0, box)."""
    return wp.vec3d(wrap_coordinate(x[0], box[0]), wrap_coordinate(x[1], box[1]), wrap_coordinate(x[2], box[2]))


@wp.func
def swept_contact_fraction(rel: wp.vec3d, disp: wp.vec3d, contact: wp.float64) -> wp.float64:
    """First fraction t in [0, 1] of the move ``disp`` [m] at which a sphere touches a fixed sphere.

    ``rel`` [m] is the fixed sphere's centre relative to the moving one, ``contact`` [m] the sum of
    the radii. Solves |rel - t disp| = contact for its smaller root (swept-sphere test); returns 1
    when the path never comes that close, 0 when the spheres already touch and the move approaches.
    """
    a = wp.dot(disp, disp)
    b = wp.dot(rel, disp)
    c = wp.dot(rel, rel) - contact * contact
    t = wp.float64(1.0)
    if c <= wp.float64(0.0):
        if b > wp.float64(0.0):
            t = wp.float64(0.0)
    elif b > wp.float64(0.0):
        disc = b * b - a * c
        if disc >= wp.float64(0.0):
            # c / (b + sqrt(disc)) is the smaller root of a t^2 - 2 b t + c = 0, without cancellation
            t = wp.min(c / (b + wp.sqrt(disc)), wp.float64(1.0))
    return t


@wp.func
def random_unit_vector(seed: int, offset: int) -> wp.vec3d:
    """A direction uniform on the unit sphere (Archimedes: z uniform in [-1, 1], azimuth uniform)."""
    state = wp.rand_init(seed, offset)
    z = wp.float64(2.0) * wp.float64(wp.randf(state)) - wp.float64(1.0)
    phi = wp.float64(6.283185307179586) * wp.float64(wp.randf(state))
    s = wp.sqrt(wp.max(wp.float64(1.0) - z * z, wp.float64(0.0)))
    return wp.vec3d(s * wp.cos(phi), s * wp.sin(phi), z)


@wp.func
def move_probability(size: int, min_size: int, alpha: wp.float64) -> wp.float64:
    """Probability [1] that a cluster of ``size`` particles moves in a sweep: (size / min_size)^alpha.

    Diffusivity ~ size^alpha (alpha < 0), normalised so that the smallest cluster always moves.
    """
    return wp.min(wp.pow(wp.float64(size) / wp.float64(min_size), alpha), wp.float64(1.0))


@wp.func
def outranks(priority_b: int, cluster_b: int, priority_a: int, cluster_a: int) -> bool:
    """True when cluster b has the higher random priority (ties broken by the larger root index)."""
    return priority_b > priority_a or (priority_b == priority_a and cluster_b > cluster_a)


# -------------------------------------------------------------------------------------- kernels ---

@wp.kernel
def scale_points(positions: wp.array(dtype=wp.vec3d), scale: wp.vec3d, scaled: wp.array(dtype=wp.vec3d)):
    """Grid coordinates g = x * n / L of every particle (cell width 1)."""
    i = wp.tid()
    x = positions[i]
    scaled[i] = wp.vec3d(x[0] * scale[0], x[1] * scale[1], x[2] * scale[2])


@wp.kernel
def select_clusters(root: wp.array(dtype=int), size: wp.array(dtype=int), min_size: int,
                    alpha: wp.float64, sweep_seed: int, step_m: wp.float64,
                    state: wp.array(dtype=int), step: wp.array(dtype=wp.vec3d), priority: wp.array(dtype=int),
                    movers: wp.array(dtype=int), mover_count: wp.array(dtype=int)):
    """Draw, per cluster and sweep, whether it moves, its step vector [m] and its priority.

    Every member recomputes its cluster's draws from rand_init(sweep_seed, 3 root + k) (k = 0: move,
    1: direction, 2: priority), so all members agree without a per-cluster pass; only the root writes
    the per-cluster arrays. Members of moving clusters are appended to ``movers``.
    """
    i = wp.tid()
    c = root[i]
    rng = wp.rand_init(sweep_seed, 3 * c)
    moves = wp.float64(wp.randf(rng)) < move_probability(size[c], min_size, alpha)
    if moves:
        slot = wp.atomic_add(mover_count, 0, 1)
        movers[slot] = i
    if i == c:
        if moves:
            state[c] = CANDIDATE
            step[c] = step_m * random_unit_vector(sweep_seed, 3 * c + 1)
            order = wp.rand_init(sweep_seed, 3 * c + 2)
            priority[c] = wp.randi(order)
        else:
            state[c] = NOT_SELECTED


@wp.kernel
def find_conflicts(grid: wp.uint64, scale: wp.vec3d, scale_max: wp.float64, pad: wp.float64, box: wp.vec3d,
                   positions: wp.array(dtype=wp.vec3d), radii: wp.array(dtype=wp.float64),
                   root: wp.array(dtype=int), state: wp.array(dtype=int), priority: wp.array(dtype=int),
                   step_m: wp.float64, movers: wp.array(dtype=int), deferred: wp.array(dtype=int)):
    """Defer a candidate cluster when a higher-priority candidate comes within r_i + r_j + 2 Delta."""
    k = wp.tid()
    i = movers[k]
    c = root[i]
    if state[c] != CANDIDATE:
        return
    xi = positions[i]
    gi = wp.vec3d(xi[0] * scale[0], xi[1] * scale[1], xi[2] * scale[2])
    query = wp.hash_grid_query(grid, gi, (radii[i] + pad) * scale_max)
    j = int(0)
    while wp.hash_grid_query_next(query, j):
        cj = root[j]
        if cj != c and state[cj] == CANDIDATE:
            if outranks(priority[cj], cj, priority[c], c):
                reach = radii[i] + radii[j] + wp.float64(2.0) * step_m
                d = minimum_image(positions[j] - xi, box)
                if wp.dot(d, d) < reach * reach:
                    deferred[c] = 1


@wp.kernel
def activate_clusters(root: wp.array(dtype=int), movers: wp.array(dtype=int), state: wp.array(dtype=int),
                      deferred: wp.array(dtype=int), cut: wp.array(dtype=wp.float64)):
    """Candidates that no higher-priority candidate blocks move in this round (root writes)."""
    i = movers[wp.tid()]
    c = root[i]
    if i != c or state[c] != CANDIDATE:
        return
    if deferred[c] == 0:
        state[c] = ACTIVE
        cut[c] = wp.float64(1.0)
    deferred[c] = 0


@wp.kernel
def cut_moves(grid: wp.uint64, scale: wp.vec3d, scale_max: wp.float64, pad: wp.float64, box: wp.vec3d,
              positions: wp.array(dtype=wp.vec3d), radii: wp.array(dtype=wp.float64),
              root: wp.array(dtype=int), state: wp.array(dtype=int), step: wp.array(dtype=wp.vec3d),
              movers: wp.array(dtype=int), cut: wp.array(dtype=wp.float64)):
    """Fraction of its step each moving cluster can take before its first contact (min over members).

    Moving clusters are tested against non-moving particles only: two clusters moving in the same
    round are more than r_i + r_j + 2 Delta apart, so their swept volumes cannot meet.
    """
    k = wp.tid()
    i = movers[k]
    c = root[i]
    if state[c] != ACTIVE:
        return
    xi = positions[i]
    disp = step[c]
    gi = wp.vec3d(xi[0] * scale[0], xi[1] * scale[1], xi[2] * scale[2])
    query = wp.hash_grid_query(grid, gi, (radii[i] + pad) * scale_max)
    j = int(0)
    t = wp.float64(1.0)
    while wp.hash_grid_query_next(query, j):
        if state[root[j]] != ACTIVE:
            contact = radii[i] + radii[j]
            tj = swept_contact_fraction(minimum_image(positions[j] - xi, box), disp, contact)
            if tj < wp.float64(1.0):
                # back off by 1e-9 of the contact distance so that rounding cannot leave an overlap
                tj = wp.max(tj - wp.float64(1.0e-9) * contact / wp.length(disp), wp.float64(0.0))
            t = wp.min(t, tj)
    if t < wp.float64(1.0):
        wp.atomic_min(cut, c, t)


@wp.kernel
def apply_moves(box: wp.vec3d, root: wp.array(dtype=int), state: wp.array(dtype=int),
                step: wp.array(dtype=wp.vec3d), cut: wp.array(dtype=wp.float64), movers: wp.array(dtype=int),
                positions: wp.array(dtype=wp.vec3d), unwrapped: wp.array(dtype=wp.vec3d)):
    """Rigid translation of each moving cluster by cut * step [m]; wrapped and unwrapped copies."""
    i = movers[wp.tid()]
    c = root[i]
    if state[c] != ACTIVE:
        return
    d = cut[c] * step[c]
    positions[i] = wrap_position(positions[i] + d, box)
    unwrapped[i] = unwrapped[i] + d


@wp.kernel
def find_touches(grid: wp.uint64, scale: wp.vec3d, scale_max: wp.float64, pad: wp.float64, box: wp.vec3d,
                 positions: wp.array(dtype=wp.vec3d), radii: wp.array(dtype=wp.float64),
                 root: wp.array(dtype=int), state: wp.array(dtype=int), gap_fraction: wp.float64,
                 movers: wp.array(dtype=int), hit: wp.array(dtype=int),
                 pairs: wp.array(dtype=wp.vec2i), separations: wp.array(dtype=wp.vec3d),
                 pair_count: wp.array(dtype=int)):
    """Record every pair (mover particle, particle of another cluster) with gap <= gap_fraction * min(r).

    Each record holds the pair and its minimum-image separation x_j - x_i [m]; candidates that are
    touched are flagged ``hit`` (they join the mover and skip the rest of this sweep).
    """
    k = wp.tid()
    i = movers[k]
    c = root[i]
    if state[c] != ACTIVE:
        return
    xi = positions[i]
    gi = wp.vec3d(xi[0] * scale[0], xi[1] * scale[1], xi[2] * scale[2])
    query = wp.hash_grid_query(grid, gi, (radii[i] + pad) * scale_max)
    j = int(0)
    while wp.hash_grid_query_next(query, j):
        cj = root[j]
        if cj != c:
            sj = state[cj]
            if sj != ACTIVE or i < j:
                d = minimum_image(positions[j] - xi, box)
                threshold = radii[i] + radii[j] + gap_fraction * wp.min(radii[i], radii[j])
                if wp.dot(d, d) <= threshold * threshold:
                    slot = wp.atomic_add(pair_count, 0, 1)
                    if slot < pairs.shape[0]:
                        pairs[slot] = wp.vec2i(i, j)
                        separations[slot] = d
                    if sj == CANDIDATE:
                        hit[cj] = 1


@wp.kernel
def finish_round(root: wp.array(dtype=int), movers: wp.array(dtype=int), state: wp.array(dtype=int),
                 hit: wp.array(dtype=int), remaining: wp.array(dtype=int)):
    """Movers of this round are done; touched candidates drop out; count the candidates left."""
    i = movers[wp.tid()]
    c = root[i]
    if i != c:
        return
    s = state[c]
    if s == ACTIVE:
        state[c] = DONE
    elif s == CANDIDATE:
        if hit[c] != 0:
            state[c] = DONE
            hit[c] = 0
        else:
            wp.atomic_add(remaining, 0, 1)


@wp.kernel
def relabel_particles(indices: wp.array(dtype=int), new_root: wp.array(dtype=int), shifts: wp.array(dtype=wp.vec3d),
                      root: wp.array(dtype=int), unwrapped: wp.array(dtype=wp.vec3d)):
    """After merges: new cluster root of each absorbed particle, and its lattice shift [m] (k * L)."""
    k = wp.tid()
    i = indices[k]
    root[i] = new_root[k]
    unwrapped[i] = unwrapped[i] + shifts[k]


@wp.kernel
def set_sizes(roots: wp.array(dtype=int), sizes: wp.array(dtype=int), size: wp.array(dtype=int)):
    """Cluster sizes [particles] of the clusters formed by merges."""
    k = wp.tid()
    size[roots[k]] = sizes[k]
