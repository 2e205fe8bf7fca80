"""Two-ball checks of the PFC laws against closed-form values (bonded and unbonded), and the
``@wp.func`` laws called on their own."""

import math

import numpy as np
import pytest
import warp as wp

from aerowarp.dem import laws
from aerowarp.dem.kernels import C_BROKEN, C_SHEAR_BROKEN
from aerowarp.dem.model import Model
from aerowarp.dem.params import Material
from aerowarp.dem.solver import Solver
from aerowarp.dem.specimen import make_specimen
from aerowarp.dem.state import State

RA, RB = 3.0e-9, 4.5e-9          # unequal radii [m], so that R_bar = lambda*min(R_A, R_B) is checked
GAP = 0.2e-9                     # bonded pairs sit apart by this gap [m]: no contact force
DT = 1.0e-15                     # fixed time step [s]
LAMBDA = 0.8


def material(**changes) -> Material:
    base = dict(damping=0.0, timestep_s=DT, bond_radius_ratio=LAMBDA, friction=0.5)
    base.update(changes)
    return Material(**base)


def two_balls(distance, mat, bonded=True, bond_distance=None, v_b=(0, 0, 0), w_b=(0, 0, 0)):
    """Ball A at the origin, ball B on +x at ``distance`` [m]; platens far away."""
    positions = np.array([[0.0, 0.0, 0.0], [distance, 0.0, 0.0]])
    spec = make_specimen(positions, [RA, RB], bonds=[[0, 1]] if bonded else None, box=(1e-7, 1e-7, 1e-7),
                         platens_z=(-1e-6, 1e-6), bond_distance=None if bond_distance is None else [bond_distance])
    model = Model.build(spec, mat, "cpu")
    state = State.from_model(model)
    state.v.assign(np.array([[0.0, 0, 0], v_b]))
    state.w.assign(np.array([[0.0, 0, 0], w_b]))
    return model, state, Solver(model, state)


def force_on_b(model, state, v_before):
    """Force on B [N] over the last step from its velocity change (no damping): m dv/dt."""
    return model.mass_np[1] * (state.v.numpy()[1] - np.asarray(v_before)) / model.dt


def bond_geometry():
    rbar = LAMBDA * min(RA, RB)
    area = math.pi * rbar ** 2
    inertia = math.pi * rbar ** 4 / 4.0
    return rbar, area, inertia, 2.0 * inertia


def test_bond_normal_stiffness_matches_kn_bar_area():
    mat = material()
    d0 = RA + RB + GAP
    stretch = 1e-11
    model, state, solver = two_balls(d0 + stretch, mat, bond_distance=d0)
    solver.step()
    _, area, _, _ = bond_geometry()
    expected = -mat.bond_kn_pa_per_m * area * stretch       # tension pulls B back towards A
    assert force_on_b(model, state, (0, 0, 0))[0] == pytest.approx(expected, rel=1e-9)
    assert model.bond_radius_np[0] == pytest.approx(LAMBDA * RA)


def test_bond_in_compression_adds_the_contact_in_parallel():
    mat = material()
    d0 = RA + RB                      # touching: a squeeze makes a contact overlap too
    squeeze = 1e-11
    model, state, solver = two_balls(d0 - squeeze, mat, bond_distance=d0)
    solver.step()
    _, area, _, _ = bond_geometry()
    kn_contact = mat.kn_n_per_m * mat.kn_n_per_m / (2 * mat.kn_n_per_m)
    expected = (mat.bond_kn_pa_per_m * area + kn_contact) * squeeze
    assert force_on_b(model, state, (0, 0, 0))[0] == pytest.approx(expected, rel=1e-9)


def test_bond_shear_stiffness():
    mat = material()
    d0 = RA + RB + GAP
    u = 1.0                           # [m/s] sideways
    model, state, solver = two_balls(d0, mat, bond_distance=d0, v_b=(0, u, 0))
    solver.step()
    _, area, _, _ = bond_geometry()
    expected = -mat.bond_ks_pa_per_m * area * u * DT
    assert state.bond_fs.numpy()[0] == pytest.approx([0.0, expected, 0.0], abs=abs(expected) * 1e-9)
    assert force_on_b(model, state, (0, u, 0))[1] == pytest.approx(expected, rel=1e-9)


def test_bond_twist_stiffness_and_sphere_inertia():
    mat = material()
    d0 = RA + RB + GAP
    omega = 1e6                       # [rad/s] about the bond axis
    model, state, solver = two_balls(d0, mat, bond_distance=d0, w_b=(omega, 0, 0))
    solver.step()
    _, _, _, polar = bond_geometry()
    expected = -mat.bond_ks_pa_per_m * polar * omega * DT
    assert state.bond_mt.numpy()[0][0] == pytest.approx(expected, rel=1e-9)
    mass_b = mat.density_kg_m3 * 4 / 3 * math.pi * RB ** 3
    inertia_b = 0.4 * mass_b * RB ** 2                  # solid sphere 2/5 m R^2
    assert state.w.numpy()[1][0] - omega == pytest.approx(expected * DT / inertia_b, rel=1e-5)  # cancellation


def test_bond_bending_stiffness():
    mat = material()
    d0 = RA + RB + GAP
    omega = 1e6                       # [rad/s] about z, normal to the bond axis
    model, state, solver = two_balls(d0, mat, bond_distance=d0, w_b=(0, 0, omega))
    solver.step()
    _, area, inertia, _ = bond_geometry()
    assert state.bond_mb.numpy()[0][2] == pytest.approx(-mat.bond_kn_pa_per_m * inertia * omega * DT, rel=1e-9)
    # the rotation also slides B's surface past A at the contact point: a shear increment
    arm_b = RB + 0.5 * GAP
    assert state.bond_fs.numpy()[0][1] == pytest.approx(-mat.bond_ks_pa_per_m * area * (-omega * arm_b) * DT, rel=1e-9)


@pytest.mark.parametrize("factor,broken", [(0.99, False), (1.01, True)])
def test_bond_breaks_in_tension_at_sigma_c(factor, broken):
    mat = material()
    d0 = RA + RB + GAP
    stretch = factor * mat.bond_tensile_strength_pa / mat.bond_kn_pa_per_m   # sigma = kn_bar * stretch
    model, state, solver = two_balls(d0 + stretch, mat, bond_distance=d0)
    solver.step()
    assert state.bond_mode.numpy()[0] == (laws.MODE_TENSION if broken else 0)
    assert state.bond_ratio.numpy()[0] == pytest.approx(factor, rel=1e-9)
    if broken:   # a broken bond carries nothing; the balls are apart, so no contact either
        assert np.all(force_on_b(model, state, (0, 0, 0)) == 0.0)
    assert (int(solver.counters()[C_BROKEN]), int(solver.counters()[C_SHEAR_BROKEN])) == ((1, 0) if broken else (0, 0))


@pytest.mark.parametrize("factor,broken", [(0.99, False), (1.01, True)])
def test_bond_breaks_in_shear_at_tau_c(factor, broken):
    mat = material()
    d0 = RA + RB + GAP
    u = factor * mat.bond_shear_strength_pa / mat.bond_ks_pa_per_m / DT      # tau = ks_bar * u * dt
    model, state, solver = two_balls(d0, mat, bond_distance=d0, v_b=(0, u, 0))
    solver.step()
    assert state.bond_mode.numpy()[0] == (laws.MODE_SHEAR if broken else 0)
    assert state.bond_ratio.numpy()[0] == pytest.approx(factor, rel=1e-9)
    # a shear break is counted among all the breaks and among the shear ones (the AE shear-crack observable)
    assert (int(solver.counters()[C_BROKEN]), int(solver.counters()[C_SHEAR_BROKEN])) == ((1, 1) if broken else (0, 0))


def test_contact_bond_breaks_at_its_force_strength():
    mat = material(bond_model="contact")
    d0 = RA + RB + GAP
    kn = mat.kn_n_per_m / 2
    for factor, mode in ((0.99, 0), (1.01, laws.MODE_TENSION)):
        stretch = factor * mat.contact_bond_normal_strength_n / kn
        model, state, solver = two_balls(d0 + stretch, mat, bond_distance=d0)
        solver.step()
        assert state.bond_mode.numpy()[0] == mode
        if mode == 0:
            assert force_on_b(model, state, (0, 0, 0))[0] == pytest.approx(-kn * stretch, rel=1e-9)


def test_unbonded_normal_force_is_series_stiffness_times_overlap():
    mat = material(kn_n_per_m=135.0)
    overlap = 2e-11
    model, state, solver = two_balls(RA + RB - overlap, mat, bonded=False)
    solver.step()
    series = 135.0 * 135.0 / (135.0 + 135.0)
    assert force_on_b(model, state, (0, 0, 0))[0] == pytest.approx(series * overlap, rel=1e-9)


def test_unbonded_balls_pull_nothing():
    model, state, solver = two_balls(RA + RB + 1e-12, material(), bonded=False)
    solver.step()
    assert np.all(force_on_b(model, state, (0, 0, 0)) == 0.0)


def test_slip_caps_shear_at_mu_fn():
    mat = material(friction=0.5)
    overlap = 2e-11
    u = 1e5                            # fast sideways: the elastic shear ks*u*dt exceeds mu*Fn at once
    model, state, solver = two_balls(RA + RB - overlap, mat, bonded=False, v_b=(0, u, 0))
    solver.step()
    fn = mat.kn_n_per_m / 2 * overlap
    assert mat.ks_n_per_m / 2 * u * DT > 2 * 0.5 * fn
    f = force_on_b(model, state, (0, u, 0))
    assert f[0] == pytest.approx(fn, rel=1e-6)
    assert f[1] == pytest.approx(-0.5 * fn, rel=1e-6)          # velocity cancellation limits the digits
    assert solver.verlet.fs.numpy()[0] == pytest.approx([0.0, -0.5 * fn, 0.0], abs=1e-9 * fn)


def test_restitution_without_damping_is_one():
    mat = material(damping=0.0, timestep_s=None, dt_safety=0.1)
    u = 1.0
    positions = np.array([[0.0, 0, 0], [RA + RB + 1e-10, 0, 0]])
    spec = make_specimen(positions, [RA, RB], box=(1e-7, 1e-7, 1e-7), platens_z=(-1e-6, 1e-6))
    model = Model.build(spec, mat, "cpu")
    state = State.from_model(model)
    state.v.assign(np.array([[u, 0, 0], [-u, 0, 0]]))
    solver = Solver(model, state)
    touched = False
    for _ in range(200000):
        solver.step()
        x = state.x.numpy()
        apart = x[1, 0] - x[0, 0] > RA + RB
        touched = touched or not apart
        if touched and apart:
            break
    assert touched and apart
    v = state.v.numpy()
    assert (v[1, 0] - v[0, 0]) / (2 * u) == pytest.approx(1.0, abs=2e-3)


def test_ball_platen_stiffness_is_in_series():
    mat = material(kn_n_per_m=135.0, wall_kn_n_per_m=1e3)
    overlap = 1e-11
    spec = make_specimen([[0.0, 0, RA - overlap]], [RA], box=(1e-7, 1e-7, 1e-7), platens_z=(0.0, 1e-6))
    model = Model.build(spec, mat, "cpu")
    state = State.from_model(model)
    solver = Solver(model, state)
    solver.step()
    force = model.mass_np[0] * state.v.numpy()[0][2] / model.dt
    assert force == pytest.approx(135.0 * 1e3 / (135.0 + 1e3) * overlap, rel=1e-9)
    assert solver.platens.read()["force_bottom_n"] == pytest.approx(force, rel=1e-12)


# --- the @wp.func laws on their own ------------------------------------------------------------

f64 = wp.float64


@wp.kernel
def _law_probe(out: wp.array(dtype=wp.float64), vec_out: wp.array(dtype=wp.vec3d)):
    out[0] = laws.series_stiffness(f64(135.0), f64(1.0e10))
    out[1] = laws.linear_normal_force(f64(100.0), f64(1.0e-10), f64(0.0), f64(1.0e-8))
    out[2] = laws.linear_normal_force(f64(100.0), f64(1.0e-10), f64(5.0), f64(1.0e-8))
    out[3] = laws.linear_normal_force(f64(100.0), f64(-1.0e-10), f64(5.0), f64(1.0e-8))
    sigma, tau = laws.parallel_bond_stresses(f64(-2.0e-9), wp.vec3d(f64(3.0e-9), f64(0.0), f64(0.0)),
                                             wp.vec3d(f64(0.0), f64(0.0), f64(1.0e-18)),
                                             wp.vec3d(f64(0.0), f64(2.0e-18), f64(0.0)), f64(3.0e-9))
    out[4] = sigma
    out[5] = tau
    out[6] = f64(laws.bond_failure_mode(f64(1.0), f64(0.5)))
    out[7] = f64(laws.bond_failure_mode(f64(0.5), f64(2.0)))
    out[8] = f64(laws.bond_failure_mode(f64(0.5), f64(0.5)))
    n = wp.vec3d(f64(0.0), f64(0.0), f64(1.0))
    vec_out[0] = laws.rotate_into_plane(wp.vec3d(f64(3.0), f64(0.0), f64(4.0)), n)
    vec_out[1] = laws.local_damping(wp.vec3d(f64(2.0), f64(-2.0), f64(2.0)), wp.vec3d(f64(1.0), f64(1.0), f64(0.0)), f64(0.7))
    vec_out[2] = laws.coulomb_shear_force(wp.vec3d(), wp.vec3d(f64(1.0), f64(0.0), f64(0.0)), f64(10.0), f64(0.5), f64(2.0))
    vec_out[3] = laws.rolling_resistance_moment(wp.vec3d(), wp.vec3d(f64(1.0), f64(0.0), f64(0.0)), f64(10.0), f64(1.0),
                                                f64(0.0), f64(2.0))


def test_laws_as_functions():
    out = wp.zeros(9, dtype=wp.float64, device="cpu")
    vec_out = wp.zeros(4, dtype=wp.vec3d, device="cpu")
    wp.launch(_law_probe, dim=1, inputs=[out, vec_out], device="cpu")
    o, v = out.numpy(), vec_out.numpy()
    assert o[0] == pytest.approx(135.0 * 1e10 / (135.0 + 1e10), rel=1e-15)
    assert o[1] == pytest.approx(1e-8, rel=1e-15)                          # Kn U
    assert o[2] == pytest.approx(100.0 * (1 + 5.0 * 1e-10 / 1e-8) * 1e-10)  # densification
    assert o[3] == 0.0                                                      # no tension
    r = 3e-9
    area, inertia = math.pi * r ** 2, math.pi * r ** 4 / 4
    assert o[4] == pytest.approx(2e-9 / area + 2e-18 * r / inertia, rel=1e-12)          # tension positive
    assert o[5] == pytest.approx(3e-9 / area + 1e-18 * r / (2 * inertia), rel=1e-12)
    assert list(o[6:9]) == [laws.MODE_TENSION, laws.MODE_SHEAR, 0]
    assert v[0] == pytest.approx([5.0, 0.0, 0.0])                           # in-plane, magnitude kept
    assert v[1] == pytest.approx([-1.4, -1.4, 0.0])                         # sign(0) = 0
    assert v[2] == pytest.approx([-1.0, 0.0, 0.0])                          # capped at mu*Fn = 1
    assert np.all(v[3] == 0.0)                                              # rolling resistance null at mu_r = 0
