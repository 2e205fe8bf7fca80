"""The contact and bond laws as pure ``@wp.func`` functions (float64, SI units).

Each law is a function a test can call on its own through a small kernel; ``kernels.py`` applies
them, one kernel per law. Conventions (PFC3D manual, thesis §5.3.4 and §5.3.7):

* ``n`` is the unit contact normal from ball A to ball B; ``overlap`` U = R_A + R_B - d [m]
  (positive when the balls overlap);
* normal forces are scalars, **compression positive** [N]; the force on B is ``fn*n + fs``;
* shear forces and moments are the ones acting **on B** [N], [N m]; A receives the opposite;
* shear forces and moments are incremental: each step the stored vector is first rotated into the
  current contact plane (:func:`rotate_into_plane`), then the increment from the relative motion
  over the step is added.
"""

from __future__ import annotations

from ..warp_setup import wp


f64 = wp.float64
vec3d = wp.vec3d

# bond failure modes, as stored in the bond arrays and reported in events
PI = wp.constant(wp.float64(3.141592653589793))
MODE_INTACT = wp.constant(0)
MODE_TENSION = wp.constant(1)
MODE_SHEAR = wp.constant(2)
MODE_NAMES = {1: "tension", 2: "shear"}


@wp.func
def series_stiffness(k_a: f64, k_b: f64) -> f64:
    """Two springs in series [N/m]: k_a*k_b/(k_a+k_b) (PFC ball stiffnesses at a contact)."""
    if k_a + k_b <= f64(0.0):
        return f64(0.0)
    return k_a * k_b / (k_a + k_b)


@wp.func
def min_image(d: vec3d, box: vec3d, periodic_xy: int) -> vec3d:
    """Minimum-image vector [m] along x and y when the lateral sides are periodic (z never wraps)."""
    if periodic_xy == 0:
        return d
    return vec3d(d[0] - box[0] * wp.round(d[0] / box[0]), d[1] - box[1] * wp.round(d[1] / box[1]), d[2])


@wp.func
def rotate_into_plane(v: vec3d, n: vec3d) -> vec3d:
    """Rotate a stored shear vector into the plane normal to ``n``, keeping its magnitude (PFC)."""
    magnitude = wp.length(v)
    p = v - wp.dot(v, n) * n
    lp = wp.length(p)
    if lp > f64(0.0):
        return p * (magnitude / lp)
    return p


@wp.func
def follow_contact_plane(v: vec3d, n: vec3d, spin_angle: f64) -> vec3d:
    """PFC's two rotations of a stored shear vector: into the new contact plane (magnitude kept),
    then about the normal by ``spin_angle`` [rad] = mean spin of the two bodies about n times dt."""
    p = rotate_into_plane(v, n)
    return p * wp.cos(spin_angle) + wp.cross(n, p) * wp.sin(spin_angle)


@wp.func
def follow_normal(v: vec3d, n: vec3d) -> vec3d:
    """A stored vector along the old normal (the twisting moment), turned onto the new normal ``n``
    with its magnitude and sense kept."""
    along = wp.dot(v, n)
    if along < f64(0.0):
        return -wp.length(v) * n
    return wp.length(v) * n


@wp.func
def linear_normal_force(kn: f64, overlap: f64, stiffening: f64, radius_sum: f64) -> f64:
    """PFC linear normal force [N], compression positive, no tension: Kn_eff*U for U > 0, else 0.

    Densification effect: Kn_eff = Kn*(1 + c*U/(R_A+R_B)); c = ``stiffening`` (null 0).
    """
    if overlap <= f64(0.0):
        return f64(0.0)
    return kn * (f64(1.0) + stiffening * overlap / radius_sum) * overlap


@wp.func
def cap_magnitude(v: vec3d, cap: f64) -> vec3d:
    """``v`` scaled down to length ``cap`` when it is longer (a slip or rolling limit)."""
    magnitude = wp.length(v)
    if magnitude > cap and magnitude > f64(0.0):
        return v * (cap / magnitude)
    return v


@wp.func
def coulomb_shear_force(fs_rotated: vec3d, shear_increment: vec3d, ks: f64, friction: f64, fn: f64) -> vec3d:
    """Incremental shear force on B [N]: Fs - ks*dUs, then capped at friction*Fn (Coulomb slip)."""
    return cap_magnitude(fs_rotated - ks * shear_increment, friction * wp.max(fn, f64(0.0)))


@wp.func
def rolling_resistance_moment(mr_rotated: vec3d, bend_increment: vec3d, ks: f64, radius_eff: f64,
                              coefficient: f64, fn: f64) -> vec3d:
    """PFC rolling-resistance (rrlinear) moment on B [N m]: Mr - kr*dtheta_b, kr = ks*Rbar^2,
    capped at mu_r*Rbar*Fn; Rbar = R_A*R_B/(R_A+R_B). ``coefficient`` mu_r = 0 gives zero (null)."""
    return cap_magnitude(mr_rotated - ks * radius_eff * radius_eff * bend_increment,
                         coefficient * radius_eff * wp.max(fn, f64(0.0)))


@wp.func
def parallel_bond_normal_force(kn_bar: f64, area: f64, distance_ref: f64, distance: f64) -> f64:
    """Parallel-bond normal force [N], compression positive: kn_bar*A*(d_ref - d).

    The total form of PFC's increment dFn = -kn_bar*A*dUn (identical for a stored reference length,
    and exactly conservative). ``distance_ref`` [m] is the centre distance at which the bond is
    stress-free (bond creation, shifted by plastic set)."""
    return kn_bar * area * (distance_ref - distance)


@wp.func
def parallel_bond_shear_force(fs_rotated: vec3d, shear_increment: vec3d, ks_bar: f64, area: f64) -> vec3d:
    """Parallel-bond shear force on B [N]: Fs_bar - ks_bar*A*dUs."""
    return fs_rotated - ks_bar * area * shear_increment


@wp.func
def parallel_bond_twist_moment(mt_rotated: vec3d, rotation_increment: vec3d, n: vec3d, ks_bar: f64, polar: f64) -> vec3d:
    """Parallel-bond twisting moment on B [N m]: Mt - ks_bar*J*dtheta_n, dtheta_n = (dtheta.n) n."""
    return mt_rotated - ks_bar * polar * (wp.dot(rotation_increment, n) * n)


@wp.func
def parallel_bond_bending_moment(mb_rotated: vec3d, rotation_increment: vec3d, n: vec3d, kn_bar: f64, inertia: f64) -> vec3d:
    """Parallel-bond bending moment on B [N m]: Mb - kn_bar*I*dtheta_s, dtheta_s = dtheta - (dtheta.n) n."""
    return mb_rotated - kn_bar * inertia * (rotation_increment - wp.dot(rotation_increment, n) * n)


@wp.func
def parallel_bond_stresses(fn: f64, fs: vec3d, mt: vec3d, mb: vec3d, radius: f64):
    """Maximum bond stresses [Pa] (PFC): sigma = -Fn/A + |Mb|*R/I (tension positive),
    tau = |Fs|/A + |Mt|*R/J, with A = pi R^2, I = pi R^4/4, J = 2I."""
    area = PI * radius * radius
    inertia = area * radius * radius / f64(4.0)
    polar = f64(2.0) * inertia
    sigma = -fn / area + wp.length(mb) * radius / inertia
    tau = wp.length(fs) / area + wp.length(mt) * radius / polar
    return sigma, tau


@wp.func
def failure_mode(ratio_tension: f64, ratio_shear: f64) -> int:
    """How a bond that breaks fails: 1 tension when its tensile load ratio (load / strength) [1] is at least its
    shear ratio, else 2 shear."""
    if ratio_tension >= ratio_shear:
        return MODE_TENSION
    return MODE_SHEAR


@wp.func
def bond_failure_mode(ratio_t: f64, ratio_s: f64) -> int:
    """0 intact, 1 tension, 2 shear from a bond's tensile and shear load ratios (sigma / sigma_c, tau / tau_c) [1]:
    it breaks when either reaches 1, in the mode of the larger (:func:`failure_mode`)."""
    if ratio_t >= f64(1.0) or ratio_s >= f64(1.0):
        return failure_mode(ratio_t, ratio_s)
    return MODE_INTACT


@wp.func
def yield_scale(stress: f64, strength: f64, yield_ratio: f64) -> f64:
    """Factor [1] that brings a bond stress above yield_ratio*strength back onto it (1 if below)."""
    limit = yield_ratio * strength
    if stress > limit:
        return limit / stress
    return f64(1.0)


@wp.func
def plastic_excess(stress: f64, strength: f64, yield_ratio: f64) -> f64:
    """Stress above the yield limit yield_ratio*strength, in units of the strength [1] (0 below): the plastic
    deformation of this step in units of the brittle failure deformation strength/k_bar."""
    return wp.max(stress - yield_ratio * strength, f64(0.0)) / strength


@wp.func
def ductile_failure(plastic: f64, yield_ratio: f64) -> int:
    """1 when a yielding bond's accumulated plastic deformation ``plastic`` [1, units of strength/k_bar] reaches
    1 - yield_ratio: it then has deformed as far as a brittle bond does when it breaks (elastic-perfectly-plastic
    bond with the brittle failure deformation; yield_ratio -> 1 recovers the brittle bond)."""
    if plastic > f64(0.0) and plastic >= f64(1.0) - yield_ratio:
        return 1
    return 0


@wp.func
def sphere_inertia(mass: f64, radius: f64) -> f64:
    """Moment of inertia of a solid sphere [kg m^2]: 2/5 m R^2."""
    return f64(0.4) * mass * radius * radius


@wp.func
def sign0(x: f64) -> f64:
    """sign(x) with sign(0) = 0 (warp's ``wp.sign`` returns 1 at 0)."""
    if x > f64(0.0):
        return f64(1.0)
    if x < f64(0.0):
        return f64(-1.0)
    return f64(0.0)


@wp.func
def local_damping(force: vec3d, velocity: vec3d, alpha: f64) -> vec3d:
    """Cundall local damping force [N] (or moment): -alpha*|F_i|*sign(v_i) per component."""
    return vec3d(-alpha * wp.abs(force[0]) * sign0(velocity[0]),
                 -alpha * wp.abs(force[1]) * sign0(velocity[1]),
                 -alpha * wp.abs(force[2]) * sign0(velocity[2]))


@wp.func
def contact_velocity(v_a: vec3d, w_a: vec3d, arm_a: vec3d, v_b: vec3d, w_b: vec3d, arm_b: vec3d) -> vec3d:
    """Velocity of B relative to A at the contact point [m/s]; arms run from each centre to it."""
    return (v_b + wp.cross(w_b, arm_b)) - (v_a + wp.cross(w_a, arm_a))
