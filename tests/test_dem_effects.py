"""Optional law terms: at their null values they change nothing (bit-identical trajectories, even
when evaluated), away from them they act; bond plasticity leaves a permanent set."""

import dataclasses

import numpy as np
import pytest

from aerowarp.dem.kernels import C_CONTACTS
from aerowarp.dem.model import Model
from aerowarp.dem.params import Material
from aerowarp.dem.solver import Solver
from aerowarp.dem.specimen import make_specimen
from aerowarp.dem.state import State

R = 3.75e-9


def bonded_lattice(seed=5):
    grid = np.array([[i, j, k] for i in range(3) for j in range(3) for k in range(4)], float)
    positions = R + 2 * R * grid + np.random.default_rng(seed).uniform(-0.03, 0.03, (36, 3)) * R
    d = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    i, j = np.nonzero(np.triu(d < 2.1 * R, 1))
    keep = np.random.default_rng(seed).random(len(i)) < 0.7          # some pairs unbonded: contacts too
    return make_specimen(positions, np.full(36, R), bonds=np.stack([i[keep], j[keep]], 1), box=(6 * R, 6 * R, 8 * R))


def trajectory(material, force_effects=False, steps=1500):
    model = Model.build(bonded_lattice(), material, "cpu", force_effects=force_effects)
    state = State.from_model(model)
    solver = Solver(model, state)
    solver.platens.set_velocity(20.0, -20.0)
    solver.run(steps)
    return np.array(state.x.numpy(), copy=True), np.array(state.w.numpy(), copy=True), solver


BASE = Material(bond_radius_ratio=1.0, bond_tensile_strength_pa=2e7, bond_shear_strength_pa=2e7)


def test_null_values_are_bit_identical_even_when_evaluated():
    x0, w0, s0 = trajectory(BASE)
    x1, w1, s1 = trajectory(BASE, force_effects=True)      # rolling resistance, plasticity evaluated at null
    scaled = dataclasses.replace(BASE, bond_stiffness_scale=1.0, bond_strength_scale=1.0, contact_stiffening=0.0,
                                 density_scale=1.0)
    x2, w2, _ = trajectory(scaled, force_effects=True)
    assert int(s0.counters()[C_CONTACTS]) > 0                         # contacts were active
    assert np.array_equal(x0, x1) and np.array_equal(w0, w1)
    assert np.array_equal(x0, x2) and np.array_equal(w0, w2)


@pytest.mark.parametrize("change", [dict(rolling_resistance=0.3), dict(contact_stiffening=5.0),
                                    dict(bond_stiffness_scale=1.5), dict(bond_yield_ratio=0.5)])
def test_each_effect_acts_away_from_its_null_value(change):
    x0, _, _ = trajectory(BASE, steps=1500)
    x1, _, _ = trajectory(dataclasses.replace(BASE, **change), steps=1500)
    assert not np.array_equal(x0, x1)


def test_bond_yield_caps_the_stress_and_leaves_a_permanent_set():
    mat = Material(damping=0.0, timestep_s=1e-15, bond_radius_ratio=1.0, bond_yield_ratio=0.5)
    d0 = 2 * R + 0.2e-9
    critical = mat.bond_tensile_strength_pa / mat.bond_kn_pa_per_m
    stretch = 0.8 * critical
    spec = make_specimen([[0, 0, 0], [d0 + stretch, 0, 0]], [R, R], bonds=[[0, 1]], box=(1e-7,) * 3,
                         platens_z=(-1e-6, 1e-6), bond_distance=[d0])
    model = Model.build(spec, mat, "cpu")
    state = State.from_model(model)
    Solver(model, state).step()
    area = np.pi * R ** 2
    force = model.mass_np[1] * state.v.numpy()[1][0] / model.dt
    assert force == pytest.approx(-0.5 * mat.bond_tensile_strength_pa * area, rel=1e-6)   # capped at yield
    assert state.bond_mode.numpy()[0] == 0                                                   # yielded, not broken
    assert state.bond_dref.numpy()[0] - d0 == pytest.approx(0.3 * critical, rel=1e-6)       # permanent set


def test_a_yielded_bond_breaks_where_a_brittle_one_does():
    """Elastic-perfectly-plastic bond (yield 0.5): it flows at half its strength and breaks once its total stretch
    reaches the brittle failure stretch sigma_c / kn_bar, i.e. once the plastic stretch reaches 0.5 of it."""
    mat = Material(damping=0.0, timestep_s=1e-15, bond_radius_ratio=1.0, bond_yield_ratio=0.5)
    d0 = 2 * R + 0.2e-9
    critical = mat.bond_tensile_strength_pa / mat.bond_kn_pa_per_m
    spec = make_specimen([[0, 0, 0], [d0, 0, 0]], [R, R], bonds=[[0, 1]], box=(1e-7,) * 3,
                         platens_z=(-1e-6, 1e-6), bond_distance=[d0])
    model = Model.build(spec, mat, "cpu")
    state = State.from_model(model)
    solver = Solver(model, state)

    def pull_to(stretch):
        state.x.assign(np.array([[0, 0, 0], [d0 + stretch, 0, 0]], np.float64))
        state.v.zero_()
        solver.step()
        return int(state.bond_mode.numpy()[0]), float(state.bond_plastic.numpy()[0])

    assert pull_to(0.8 * critical) == (0, pytest.approx(0.3, rel=1e-6))     # yielded: plastic stretch 0.3 critical
    assert pull_to(0.98 * critical) == (0, pytest.approx(0.48, rel=1e-6))   # still below the brittle stretch
    mode, plastic = pull_to(1.01 * critical)
    assert mode == 1 and plastic == pytest.approx(0.51, rel=1e-6)           # broken in tension at the brittle stretch
