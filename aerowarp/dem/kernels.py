"""One warp kernel per law, and the integrator (float64, SI units).

A step launches, in order: :func:`move_platens` (1 thread), :func:`eval_bonds` (one thread per
bonded pair: the bond law and that pair's linear contact), :func:`eval_contacts` (one thread per
particle over its half Verlet list: the linear contact law), :func:`eval_platens` (one thread per
particle: the ball-platen contact law; in three-point bending :func:`move_rollers` and
:func:`eval_rollers` replace the platen contacts) and :func:`integrate` (central differences with
Cundall damping). Forces are accumulated with ``wp.atomic_add``: on the CPU a launch runs on one thread, so
the sums are deterministic; on CUDA the summation order (and so the last bits) may vary.
"""

from __future__ import annotations

from ..warp_setup import wp

from .laws import (PI, MODE_INTACT, MODE_SHEAR, bond_failure_mode, contact_velocity, coulomb_shear_force, ductile_failure,
                   failure_mode, linear_normal_force, local_damping, min_image, parallel_bond_bending_moment,
                   parallel_bond_normal_force, parallel_bond_shear_force, parallel_bond_stresses,
                   parallel_bond_twist_moment, plastic_excess, rolling_resistance_moment, follow_contact_plane, follow_normal, yield_scale)


f64 = wp.float64
vec3d = wp.vec3d

BOND_NONE = 0
BOND_PARALLEL = 1
BOND_CONTACT = 2

# slots of the platen array (float64)
P_Z_BOTTOM, P_Z_TOP, P_V_BOTTOM, P_V_TOP, P_F_BOTTOM, P_F_TOP, P_SERVO_ON, P_SERVO_FORCE, P_SERVO_GAIN, P_SERVO_VMAX = range(10)
PLATEN_SLOTS = 10
# slots of one roller in the roller array (float64): centre x, z [m], radius [m], z velocity [m/s],
# force on the roller x, z [N]; rollers are rigid cylinders along y (three-point bending)
R_X, R_Z, R_RADIUS, R_VZ, R_FX, R_FZ = range(6)
ROLLER_SLOTS = 6
# slots of the counter array (int32): step, broken bonds, of them broken in shear, contacts, rebuild flag
C_STEP, C_BROKEN, C_SHEAR_BROKEN, C_CONTACTS, C_REBUILD = range(5)
COUNTER_SLOTS = 5


@wp.struct
class LawParams:
    """Scalars of the laws, SI units (built by ``Model``)."""

    dt: f64                 # time step [s]
    kn: f64                 # ball-ball normal stiffness, in series [N/m]
    ks: f64                 # ball-ball shear stiffness, in series [N/m]
    friction: f64           # [1]
    stiffening: f64         # densification coefficient c [1]
    rolling: f64            # rolling-resistance coefficient mu_r [1]
    rolling_on: int         # evaluate the rolling-resistance term (0: skip it)
    bond_model: int         # BOND_NONE / BOND_PARALLEL / BOND_CONTACT
    kn_bar: f64             # [Pa/m]
    ks_bar: f64             # [Pa/m]
    sigma_c: f64            # [Pa]
    tau_c: f64              # [Pa]
    yield_ratio: f64        # [1]
    yield_on: int           # evaluate bond plasticity (0: skip it)
    cb_normal: f64          # contact-bond tensile strength [N]
    cb_shear: f64           # contact-bond shear strength [N]
    wall_kn: f64            # ball-platen normal stiffness, in series [N/m]
    wall_ks: f64            # ball-platen shear stiffness, in series [N/m]
    wall_friction: f64      # [1]
    damping: f64            # Cundall alpha [1]
    box: vec3d              # lateral period [m] (x, y used when periodic)
    periodic_xy: int
    h0: f64                 # initial platen gap [m]
    half_skin: f64          # Verlet list rebuild threshold [m]


@wp.func
def strain_now(platen: wp.array(dtype=f64), h0: f64) -> f64:
    """Nominal axial strain [1] (compression positive) from the platen gap."""
    return (h0 - (platen[P_Z_TOP] - platen[P_Z_BOTTOM])) / h0


@wp.func
def contact_law(n: vec3d, overlap: f64, rel_velocity: vec3d, rotation_increment: vec3d, spin: f64, fs_old: vec3d,
                mr_old: vec3d, radius_a: f64, radius_b: f64, p: LawParams):
    """Linear contact (PFC) for one pair: normal force [N] (compression +), shear force on B [N],
    rolling moment on B [N m]. Not touching: everything zero (the contact is gone)."""
    if overlap <= f64(0.0):
        return f64(0.0), vec3d(), vec3d()
    rsum = radius_a + radius_b
    fn = linear_normal_force(p.kn, overlap, p.stiffening, rsum)
    dus = (rel_velocity - wp.dot(rel_velocity, n) * n) * p.dt
    fs = coulomb_shear_force(follow_contact_plane(fs_old, n, spin), dus, p.ks, p.friction, fn)
    mr = vec3d()
    if p.rolling_on != 0:
        bend = rotation_increment - wp.dot(rotation_increment, n) * n
        mr = rolling_resistance_moment(follow_contact_plane(mr_old, n, spin), bend, p.ks, radius_a * radius_b / rsum, p.rolling, fn)
    return fn, fs, mr


@wp.func
def apply_pair(a: int, b: int, force_on_b: vec3d, moment_on_b: vec3d, arm_a: vec3d, arm_b: vec3d,
               force: wp.array(dtype=vec3d), moment: wp.array(dtype=vec3d)):
    """Newton's third law: B gets F and M plus arm_b x F; A gets -F, -M and arm_a x (-F)."""
    wp.atomic_add(force, b, force_on_b)
    wp.atomic_sub(force, a, force_on_b)
    wp.atomic_add(moment, b, moment_on_b + wp.cross(arm_b, force_on_b))
    wp.atomic_add(moment, a, -moment_on_b - wp.cross(arm_a, force_on_b))


@wp.func
def record_break(k: int, mode: int, position: vec3d, bond_mode: wp.array(dtype=wp.int32),
                 break_step: wp.array(dtype=wp.int32), break_strain: wp.array(dtype=f64),
                 break_position: wp.array(dtype=vec3d), platen: wp.array(dtype=f64),
                 counters: wp.array(dtype=wp.int32), h0: f64):
    """Bond ``k`` breaks in failure ``mode`` (laws.failure_mode) at ``position`` [m]: its event (step, platen
    strain [1], position) is kept, and it is counted among every break and, apart, the shear breaks."""
    bond_mode[k] = mode
    break_step[k] = counters[C_STEP]
    break_strain[k] = strain_now(platen, h0)
    break_position[k] = position
    wp.atomic_add(counters, C_BROKEN, 1)
    if mode == MODE_SHEAR:
        wp.atomic_add(counters, C_SHEAR_BROKEN, 1)


@wp.kernel
def move_platens(platen: wp.array(dtype=f64), counters: wp.array(dtype=wp.int32), p: LawParams):
    """Platen motion for this step: given velocities, or a servo to a force target (mean platen force)."""
    if platen[P_SERVO_ON] > f64(0.0):
        measured = f64(0.5) * (platen[P_F_BOTTOM] + platen[P_F_TOP])
        speed = wp.clamp(platen[P_SERVO_GAIN] * (platen[P_SERVO_FORCE] - measured), -platen[P_SERVO_VMAX], platen[P_SERVO_VMAX])
        platen[P_V_BOTTOM] = speed
        platen[P_V_TOP] = -speed
    platen[P_Z_BOTTOM] = platen[P_Z_BOTTOM] + platen[P_V_BOTTOM] * p.dt
    platen[P_Z_TOP] = platen[P_Z_TOP] + platen[P_V_TOP] * p.dt
    platen[P_F_BOTTOM] = f64(0.0)
    platen[P_F_TOP] = f64(0.0)
    counters[C_STEP] = counters[C_STEP] + 1
    counters[C_CONTACTS] = 0


@wp.kernel
def eval_bonds(bond_a: wp.array(dtype=wp.int32), bond_b: wp.array(dtype=wp.int32), bond_radius: wp.array(dtype=f64),
               bond_dref: wp.array(dtype=f64), bond_mode: wp.array(dtype=wp.int32), bond_fs: wp.array(dtype=vec3d),
               bond_mt: wp.array(dtype=vec3d), bond_mb: wp.array(dtype=vec3d), bond_plastic: wp.array(dtype=f64),
               pair_fs: wp.array(dtype=vec3d),
               pair_mr: wp.array(dtype=vec3d), bond_ratio: wp.array(dtype=f64), break_step: wp.array(dtype=wp.int32),
               break_strain: wp.array(dtype=f64), break_position: wp.array(dtype=vec3d),
               x: wp.array(dtype=vec3d), v: wp.array(dtype=vec3d), w: wp.array(dtype=vec3d), radius: wp.array(dtype=f64),
               force: wp.array(dtype=vec3d), moment: wp.array(dtype=vec3d), platen: wp.array(dtype=f64),
               counters: wp.array(dtype=wp.int32), p: LawParams):
    """Bonded pairs: the parallel bond (or contact bond) while intact, plus the pair's linear contact.

    Bonded pairs are left out of the Verlet list, so this kernel owns their contact for good, also
    after the bond has broken."""
    k = wp.tid()
    a = bond_a[k]
    b = bond_b[k]
    ra = radius[a]
    rb = radius[b]
    d = min_image(x[b] - x[a], p.box, p.periodic_xy)
    dist = wp.length(d)
    n = d / dist
    overlap = ra + rb - dist
    arm_a = n * (ra - f64(0.5) * overlap)
    arm_b = -n * (rb - f64(0.5) * overlap)
    rel = contact_velocity(v[a], w[a], arm_a, v[b], w[b], arm_b)
    dtheta = (w[b] - w[a]) * p.dt
    spin = f64(0.5) * wp.dot(w[a] + w[b], n) * p.dt
    mode = bond_mode[k]
    total_force = vec3d()
    total_moment = vec3d()
    if p.bond_model == BOND_CONTACT and mode == MODE_INTACT:
        # PFC contact bond: force only, tension allowed, no slip, strengths in newtons; stress-free at creation
        fn = p.kn * (bond_dref[k] - dist)
        dus = (rel - wp.dot(rel, n) * n) * p.dt
        fs = follow_contact_plane(pair_fs[k], n, spin) - p.ks * dus
        ratio_t = -fn / p.cb_normal
        ratio_s = wp.length(fs) / p.cb_shear
        ratio = wp.max(ratio_t, ratio_s)
        bond_ratio[k] = ratio
        if ratio >= f64(1.0):
            record_break(k, failure_mode(ratio_t, ratio_s), x[a] + arm_a, bond_mode, break_step, break_strain,
                         break_position, platen, counters, p.h0)
            fn = wp.max(fn, f64(0.0))
            fs = vec3d()
        pair_fs[k] = fs
        total_force = fn * n + fs
    else:
        fn_c, fs_c, mr_c = contact_law(n, overlap, rel, dtheta, spin, pair_fs[k], pair_mr[k], ra, rb, p)
        pair_fs[k] = fs_c
        pair_mr[k] = mr_c
        total_force = fn_c * n + fs_c
        total_moment = mr_c
        if fn_c > f64(0.0):
            wp.atomic_add(counters, C_CONTACTS, 1)
        if p.bond_model == BOND_PARALLEL and mode == MODE_INTACT:
            rbar = bond_radius[k]
            area = PI * rbar * rbar
            inertia = area * rbar * rbar / f64(4.0)
            polar = f64(2.0) * inertia
            dus = (rel - wp.dot(rel, n) * n) * p.dt
            fn_b = parallel_bond_normal_force(p.kn_bar, area, bond_dref[k], dist)
            fs_b = parallel_bond_shear_force(follow_contact_plane(bond_fs[k], n, spin), dus, p.ks_bar, area)
            mt_b = parallel_bond_twist_moment(follow_normal(bond_mt[k], n), dtheta, n, p.ks_bar, polar)
            mb_b = parallel_bond_bending_moment(follow_contact_plane(bond_mb[k], n, spin), dtheta, n, p.kn_bar, inertia)
            sigma, tau = parallel_bond_stresses(fn_b, fs_b, mt_b, mb_b, rbar)
            ratio_t = sigma / p.sigma_c
            ratio_s = tau / p.tau_c
            bond_ratio[k] = wp.max(ratio_t, ratio_s)
            new_mode = bond_failure_mode(ratio_t, ratio_s)
            if p.yield_on != 0 and new_mode == MODE_INTACT:
                # a yielding bond breaks once its plastic deformation adds up to 1 - yield_ratio (laws.ductile_failure)
                plastic = (bond_plastic[k] + plastic_excess(sigma, p.sigma_c, p.yield_ratio)
                           + plastic_excess(tau, p.tau_c, p.yield_ratio))
                bond_plastic[k] = plastic
                if ductile_failure(plastic, p.yield_ratio) != 0:
                    new_mode = failure_mode(ratio_t, ratio_s)
            if new_mode != MODE_INTACT:
                record_break(k, new_mode, x[a] + arm_a, bond_mode, break_step, break_strain, break_position, platen,
                             counters, p.h0)
                bond_fs[k] = vec3d()
                bond_mt[k] = vec3d()
                bond_mb[k] = vec3d()
            else:
                if p.yield_on != 0:
                    # plasticity: cap the elastic stress at yield_ratio*strength; the excess becomes permanent set
                    s_sigma = yield_scale(sigma, p.sigma_c, p.yield_ratio)
                    if s_sigma < f64(1.0):
                        if fn_b < f64(0.0):
                            fn_b = fn_b * s_sigma
                            mb_b = mb_b * s_sigma
                        else:
                            target = (p.yield_ratio * p.sigma_c + fn_b / area) * inertia / rbar
                            mb_b = mb_b * (target / wp.length(mb_b))
                        bond_dref[k] = dist + fn_b / (p.kn_bar * area)
                    s_tau = yield_scale(tau, p.tau_c, p.yield_ratio)
                    if s_tau < f64(1.0):
                        fs_b = fs_b * s_tau
                        mt_b = mt_b * s_tau
                bond_fs[k] = fs_b
                bond_mt[k] = mt_b
                bond_mb[k] = mb_b
                total_force = total_force + fn_b * n + fs_b
                total_moment = total_moment + mt_b + mb_b
    apply_pair(a, b, total_force, total_moment, arm_a, arm_b, force, moment)


@wp.kernel
def eval_contacts(neighbours: wp.array(dtype=wp.int32), neighbour_count: wp.array(dtype=wp.int32), capacity: int,
                  slot_fs: wp.array(dtype=vec3d), slot_mr: wp.array(dtype=vec3d),
                  x: wp.array(dtype=vec3d), v: wp.array(dtype=vec3d), w: wp.array(dtype=vec3d), radius: wp.array(dtype=f64),
                  force: wp.array(dtype=vec3d), moment: wp.array(dtype=vec3d), counters: wp.array(dtype=wp.int32),
                  p: LawParams):
    """Unbonded pairs from the half Verlet list of particle a (partners b > a): the linear contact law."""
    a = wp.tid()
    ra = radius[a]
    xa = x[a]
    va = v[a]
    wa = w[a]
    fa = vec3d()
    ma = vec3d()
    touching = int(0)
    for s in range(neighbour_count[a]):
        slot = a * capacity + s
        b = neighbours[slot]
        rb = radius[b]
        d = min_image(x[b] - xa, p.box, p.periodic_xy)
        dist2 = wp.dot(d, d)
        reach = ra + rb
        if dist2 >= reach * reach:
            slot_fs[slot] = vec3d()
            slot_mr[slot] = vec3d()
            continue
        dist = wp.sqrt(dist2)
        n = d / dist
        overlap = reach - dist
        arm_a = n * (ra - f64(0.5) * overlap)
        arm_b = -n * (rb - f64(0.5) * overlap)
        rel = contact_velocity(va, wa, arm_a, v[b], w[b], arm_b)
        spin = f64(0.5) * wp.dot(wa + w[b], n) * p.dt
        fn, fs, mr = contact_law(n, overlap, rel, (w[b] - wa) * p.dt, spin, slot_fs[slot], slot_mr[slot], ra, rb, p)
        slot_fs[slot] = fs
        slot_mr[slot] = mr
        fb = fn * n + fs
        wp.atomic_add(force, b, fb)
        wp.atomic_add(moment, b, mr + wp.cross(arm_b, fb))
        fa = fa - fb
        ma = ma - mr - wp.cross(arm_a, fb)
        touching += 1
    if touching > 0:
        wp.atomic_add(force, a, fa)
        wp.atomic_add(moment, a, ma)
        wp.atomic_add(counters, C_CONTACTS, touching)


@wp.func
def platen_contact(z_gap: f64, r: f64, up: f64, v: vec3d, w: vec3d, fs_old: vec3d, p: LawParams):
    """Ball-platen linear contact. ``z_gap`` [m]: distance from the ball centre to the platen plane,
    ``up`` = +1 for the bottom platen (its normal points +z), -1 for the top one. Returns the normal
    force [N] (compression +), the total force on the ball [N] and the arm [m] to the contact point."""
    overlap = r - z_gap
    n = vec3d(f64(0.0), f64(0.0), up)
    if overlap <= f64(0.0):
        return f64(0.0), vec3d(), vec3d(), vec3d()
    arm = -n * (r - f64(0.5) * overlap)
    rel = v + wp.cross(w, arm)   # platens do not move sideways
    dus = vec3d(rel[0], rel[1], f64(0.0)) * p.dt
    fn = linear_normal_force(p.wall_kn, overlap, f64(0.0), r)
    fs = coulomb_shear_force(vec3d(fs_old[0], fs_old[1], f64(0.0)), dus, p.wall_ks, p.wall_friction, fn)
    return fn, fn * n + fs, fs, arm


@wp.kernel
def eval_platens(x: wp.array(dtype=vec3d), v: wp.array(dtype=vec3d), w: wp.array(dtype=vec3d), radius: wp.array(dtype=f64),
                 wall_fs_bottom: wp.array(dtype=vec3d), wall_fs_top: wp.array(dtype=vec3d),
                 force: wp.array(dtype=vec3d), moment: wp.array(dtype=vec3d), platen: wp.array(dtype=f64), p: LawParams):
    """Ball-platen contacts (linear, ball and platen stiffness in series, Coulomb friction); the
    platen forces are summed into the platen array (compression positive)."""
    i = wp.tid()
    xi = x[i]
    r = radius[i]
    fn_b, f_b, fs_b, arm_b = platen_contact(xi[2] - platen[P_Z_BOTTOM], r, f64(1.0), v[i], w[i], wall_fs_bottom[i], p)
    fn_t, f_t, fs_t, arm_t = platen_contact(platen[P_Z_TOP] - xi[2], r, f64(-1.0), v[i], w[i], wall_fs_top[i], p)
    wall_fs_bottom[i] = fs_b
    wall_fs_top[i] = fs_t
    if fn_b > f64(0.0) or fn_t > f64(0.0):
        force[i] = force[i] + f_b + f_t
        moment[i] = moment[i] + wp.cross(arm_b, f_b) + wp.cross(arm_t, f_t)
        if fn_b > f64(0.0):
            wp.atomic_add(platen, P_F_BOTTOM, fn_b)
        if fn_t > f64(0.0):
            wp.atomic_add(platen, P_F_TOP, fn_t)


@wp.kernel
def move_rollers(roller: wp.array(dtype=f64), p: LawParams):
    """Roller motion for this step (one thread per roller): z += v_z dt [m]; the roller forces are cleared."""
    o = wp.tid() * ROLLER_SLOTS
    roller[o + R_Z] = roller[o + R_Z] + roller[o + R_VZ] * p.dt
    roller[o + R_FX] = f64(0.0)
    roller[o + R_FZ] = f64(0.0)


@wp.kernel
def eval_rollers(x: wp.array(dtype=vec3d), radius: wp.array(dtype=f64), force: wp.array(dtype=vec3d),
                 roller: wp.array(dtype=f64), rollers: int, p: LawParams):
    """Ball-roller contacts: rigid, frictionless cylinders along y (the supports and the loading nose of
    a three-point bend); linear normal law with ball and roller stiffness in series (``wall_kn``), along
    the line from the roller's axis to the ball centre. The reactions are summed into the roller array."""
    i = wp.tid()
    xi = x[i]
    r = radius[i]
    total = vec3d()
    touching = int(0)
    for k in range(rollers):
        o = k * ROLLER_SLOTS
        d = vec3d(xi[0] - roller[o + R_X], f64(0.0), xi[2] - roller[o + R_Z])
        reach = r + roller[o + R_RADIUS]
        if wp.dot(d, d) < reach * reach:
            distance = wp.length(d)
            if distance > f64(0.0):
                f = linear_normal_force(p.wall_kn, reach - distance, f64(0.0), r) / distance * d
                total = total + f
                touching += 1
                wp.atomic_add(roller, o + R_FX, -f[0])
                wp.atomic_add(roller, o + R_FZ, -f[2])
    if touching > 0:
        force[i] = force[i] + total


@wp.kernel
def integrate(x: wp.array(dtype=vec3d), v: wp.array(dtype=vec3d), w: wp.array(dtype=vec3d),
              force: wp.array(dtype=vec3d), moment: wp.array(dtype=vec3d), inv_mass: wp.array(dtype=f64),
              inv_inertia: wp.array(dtype=f64), x_built: wp.array(dtype=vec3d), counters: wp.array(dtype=wp.int32),
              p: LawParams):
    """Central differences (PFC; velocity Verlet with half-step velocities) with Cundall local damping
    on force and moment, then forces are cleared and the Verlet displacement is checked."""
    i = wp.tid()
    f = force[i]
    vi = v[i] + (f + local_damping(f, v[i], p.damping)) * (inv_mass[i] * p.dt)
    m = moment[i]
    wi = w[i] + (m + local_damping(m, w[i], p.damping)) * (inv_inertia[i] * p.dt)
    xi = x[i] + vi * p.dt
    if p.periodic_xy != 0:
        xi = vec3d(xi[0] - p.box[0] * wp.floor(xi[0] / p.box[0]), xi[1] - p.box[1] * wp.floor(xi[1] / p.box[1]), xi[2])
    v[i] = vi
    w[i] = wi
    x[i] = xi
    force[i] = vec3d()
    moment[i] = vec3d()
    moved = min_image(xi - x_built[i], p.box, p.periodic_xy)
    if wp.dot(moved, moved) > p.half_skin * p.half_skin:
        counters[C_REBUILD] = 1


@wp.kernel
def observe(x: wp.array(dtype=vec3d), v: wp.array(dtype=vec3d), w: wp.array(dtype=vec3d), mass: wp.array(dtype=f64),
            inertia: wp.array(dtype=f64), radius: wp.array(dtype=f64), lateral_mask: wp.array(dtype=wp.int32),
            out: wp.array(dtype=f64), p: LawParams):
    """Logged sums: kinetic energy (translation, rotation) [J], lateral moments of the masked
    particles [m, m^2], and the largest per-step move relative to the radius [1] (blow-up check)."""
    i = wp.tid()
    vi = v[i]
    wi = w[i]
    wp.atomic_add(out, 0, f64(0.5) * mass[i] * wp.dot(vi, vi))
    wp.atomic_add(out, 1, f64(0.5) * inertia[i] * wp.dot(wi, wi))
    if lateral_mask[i] != 0:
        xi = x[i]
        wp.atomic_add(out, 2, f64(1.0))
        wp.atomic_add(out, 3, xi[0])
        wp.atomic_add(out, 4, xi[1])
        wp.atomic_add(out, 5, xi[0] * xi[0] + xi[1] * xi[1])
    wp.atomic_max(out, 6, wp.length(vi) * p.dt / radius[i])
    if not wp.isfinite(x[i]):
        wp.atomic_add(out, 7, f64(1.0))
