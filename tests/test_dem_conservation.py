"""Undamped elastic bonded clusters: energy is conserved, linear and angular momentum too."""

import numpy as np

from aerowarp.dem.kernels import C_CONTACTS
from aerowarp.dem.model import Model
from aerowarp.dem.params import Material
from aerowarp.dem.solver import Solver
from aerowarp.dem.specimen import make_specimen
from aerowarp.dem.state import State

R = 3.75e-9


def cube_cluster(gap=0.05 * R, seed=3):
    """Eight balls on the corners of a cube, bonded along its 12 edges (and two face diagonals),
    apart by ``gap`` [m] so that no contact forms; radii vary by 10 %."""
    rng = np.random.default_rng(seed)
    spacing = 2 * R + gap
    corners = np.array([[i, j, k] for i in range(2) for j in range(2) for k in range(2)], float) * spacing
    edges = [(a, b) for a in range(8) for b in range(a + 1, 8) if np.isclose(np.linalg.norm(corners[a] - corners[b]), spacing)]
    edges += [(0, 3), (4, 7)]
    radii = R * (1 + 0.05 * rng.uniform(-1, 1, 8))
    centre = corners + 0.5e-7
    return centre, radii, np.array(edges), rng


def elastic_energy(model, state, solver):
    """Kinetic + bond + contact elastic energy [J] (PFC springs: F^2/(2k), M^2/(2k_rot))."""
    m, s, p = model, state, model.params
    v, w = s.v.numpy(), s.w.numpy()
    kinetic = 0.5 * np.sum(m.mass_np * np.sum(v ** 2, axis=1)) + 0.5 * np.sum(m.inertia_np * np.sum(w ** 2, axis=1))
    spec = m.specimen
    x = s.x.numpy()
    d = np.linalg.norm(x[spec.bonds[:, 1]] - x[spec.bonds[:, 0]], axis=1)
    rbar = m.bond_radius_np
    area = np.pi * rbar ** 2
    inertia = area * rbar ** 2 / 4
    dref = s.bond_dref.numpy()
    bond = 0.5 * p.kn_bar * area * (d - dref) ** 2
    bond += 0.5 * np.sum(s.bond_fs.numpy() ** 2, axis=1) / (p.ks_bar * area)
    bond += 0.5 * np.sum(s.bond_mt.numpy() ** 2, axis=1) / (p.ks_bar * 2 * inertia)
    bond += 0.5 * np.sum(s.bond_mb.numpy() ** 2, axis=1) / (p.kn_bar * inertia)
    return kinetic + float(np.sum(bond))


def run_cluster(steps, velocities_scale=0.05, material=None):
    centre, radii, edges, rng = cube_cluster()
    mat = material or Material(damping=0.0, bond_radius_ratio=1.0, dt_safety=0.5)
    spec = make_specimen(centre, radii, bonds=edges, box=(2e-7, 2e-7, 2e-7), platens_z=(-1e-6, 1e-6))
    model = Model.build(spec, mat, "cpu")
    state = State.from_model(model)
    # velocities whose displacements stay far below the gap: a purely elastic (bonded) response
    v = rng.normal(size=(8, 3)) * velocities_scale
    w = rng.normal(size=(8, 3)) * velocities_scale / R
    state.v.assign(v - np.average(v, axis=0, weights=model.mass_np))
    state.w.assign(w)
    return model, state, Solver(model, state)


def test_energy_is_conserved_without_damping():
    model, state, solver = run_cluster(0)
    energies = []
    for _ in range(10_000):
        solver.step()
        energies.append(elastic_energy(model, state, solver))
    energies = np.array(energies)
    start, end = energies[:500].mean(), energies[-500:].mean()
    assert state.bond_mode.numpy().max() == 0 and int(solver.counters()[C_CONTACTS]) == 0   # elastic, no contacts
    assert abs(end - start) / start < 1e-3
    assert np.ptp(energies) / start < 0.05      # leapfrog: bounded oscillation of the half-step KE


def momenta(model, state):
    x, v, w = state.x.numpy(), state.v.numpy(), state.w.numpy()
    mv = model.mass_np[:, None] * v
    return mv.sum(axis=0), (np.cross(x, mv) + model.inertia_np[:, None] * w).sum(axis=0)


def test_linear_and_angular_momentum_are_conserved():
    # a bonded cluster hit by an unbonded ball: bonds, contacts and friction all act
    centre, radii, edges, rng = cube_cluster()
    projectile = centre.mean(axis=0) + np.array([0.0, 0.3 * R, 3.5 * R])
    positions = np.vstack([centre, projectile])
    radii = np.append(radii, R)
    mat = Material(damping=0.0, bond_radius_ratio=1.0, friction=0.4)
    spec = make_specimen(positions, radii, bonds=edges, box=(2e-7, 2e-7, 2e-7), platens_z=(-1e-6, 1e-6))
    model = Model.build(spec, mat, "cpu")
    state = State.from_model(model)
    v = np.zeros((9, 3))
    v[8] = [20.0, 5.0, -60.0]
    w = rng.normal(size=(9, 3)) * 1e9
    state.v.assign(v)
    state.w.assign(w)
    solver = Solver(model, state)
    p0, l0 = momenta(model, state)
    contacts = 0
    for _ in range(4000):
        solver.step()
        contacts = max(contacts, int(solver.counters()[C_CONTACTS]))
    p1, l1 = momenta(model, state)
    assert contacts > 0
    scale_p = np.linalg.norm(model.mass_np[:, None] * np.abs(v), axis=1).sum()
    assert np.linalg.norm(p1 - p0) / scale_p < 1e-12
    x = state.x.numpy()
    scale_l = np.linalg.norm(x, axis=1).max() * scale_p + np.sum(model.inertia_np * np.linalg.norm(w, axis=1))
    assert np.linalg.norm(l1 - l0) / scale_l < 1e-10
