"""A simple cubic lattice under compression (Eq. 1), the same result at two unit scalings, and the
platen force against the sum of its contact forces."""

import numpy as np
import pytest

from aerowarp.dem.kernels import P_Z_BOTTOM, P_Z_TOP
from aerowarp.dem.model import Model
from aerowarp.dem.params import Material
from aerowarp.dem.solver import Solver
from aerowarp.dem.specimen import make_specimen
from aerowarp.dem.state import State
from aerowarp.protocols.compression import UniaxialCompression
from aerowarp.protocols.run import run_protocol

R = 3.75e-9


def lattice(nx=3, nz=4, radius=R, jitter=0.0, seed=0):
    """Simple cubic lattice of touching balls [m]; ``jitter`` moves each ball by up to that fraction of R."""
    grid = np.array([[i, j, k] for i in range(nx) for j in range(nx) for k in range(nz)], float)
    positions = radius + 2 * radius * grid
    if jitter:
        positions += np.random.default_rng(seed).uniform(-jitter, jitter, positions.shape) * radius
    box = (2 * radius * nx, 2 * radius * nx, 2 * radius * nz)
    return positions, box


def compress(spec, mat, strain, speed):
    model = Model.build(spec, mat, "cpu")
    solver = Solver(model, State.from_model(model))
    run = run_protocol(solver, UniaxialCompression(strain, speed), log_rows=200)
    return model, run.curve


def test_cubic_lattice_modulus_is_kn_over_4r():
    positions, box = lattice()
    spec = make_specimen(positions, np.full(len(positions), R), box=box)
    mat = Material(bond_model="none", kn_n_per_m=135.0, ks_n_per_m=130.0, damping=0.7, mass_scaling=False)
    _, curve = compress(spec, mat, 0.006, 0.3)
    eps, sig = curve["strain"], curve["stress_pa"]
    keep = (eps > 0.002) & (eps < 0.006)
    modulus = np.polyfit(eps[keep], sig[keep], 1)[0]
    assert modulus == pytest.approx(135.0 / (4 * R), rel=0.03)        # Eq. 1 with ball stiffnesses in series


def scaled_run(scale):
    """The same bonded, jittered lattice at length scale ``scale`` (1: nanometres, 1e9: metres),
    with every parameter scaled to keep the dimensionless groups (masses and stiffnesses unchanged)."""
    positions, box = lattice(nx=3, nz=3, jitter=0.02, seed=4)
    positions, box = positions * scale, np.array(box) * scale
    radii = np.full(len(positions), R * scale)
    d = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    i, j = np.nonzero(np.triu(d < 2.1 * R * scale, 1))
    spec = make_specimen(positions, radii, bonds=np.stack([i, j], 1), box=box)
    mat = Material(density_kg_m3=480.0 / scale ** 3, bond_kn_pa_per_m=1.82e15 / scale ** 2,
                   bond_ks_pa_per_m=1.82e15 / scale ** 2, bond_tensile_strength_pa=1.9e7 / scale,
                   bond_shear_strength_pa=1.9e7 / scale, bond_radius_ratio=1.0, damping=0.7)
    model, curve = compress(spec, mat, 0.05, 20.0 * scale)
    return model, curve


def test_same_dimensionless_result_at_two_unit_scalings():
    nano_model, nano = scaled_run(1.0)
    metre_model, metre = scaled_run(1e9)
    assert metre_model.dt == pytest.approx(nano_model.dt, rel=1e-12)
    assert len(nano["strain"]) == len(metre["strain"])
    np.testing.assert_allclose(metre["strain"], nano["strain"], rtol=1e-9, atol=1e-12)
    # sigma * R / kn is dimensionless. The sign(v) of local damping flips on round-off-sized
    # velocities, so the two runs drift apart at round-off level and then slowly: compare to 1 %.
    nano_s = nano["stress_pa"] * R / 135.0
    metre_s = metre["stress_pa"] * (R * 1e9) / 135.0
    assert np.max(nano_s) > 0
    assert np.max(np.abs(metre_s - nano_s)) < 1e-2 * np.max(nano_s)
    assert metre_s[:4] == pytest.approx(nano_s[:4], rel=1e-9)      # identical before the first sign flip


def test_platen_force_is_the_sum_of_its_contact_forces():
    positions, box = lattice(jitter=0.05, seed=2)
    spec = make_specimen(positions, np.full(len(positions), R), box=box)
    mat = Material(bond_model="none", wall_kn_n_per_m=500.0)
    model = Model.build(spec, mat, "cpu")
    state = State.from_model(model)
    solver = Solver(model, state)
    solver.platens.set_velocity(5.0, -5.0)
    solver.run(300)
    x = np.array(state.x.numpy(), copy=True)
    solver.step()
    platen = state.platen.numpy()
    kw = 135.0 * 500.0 / (135.0 + 500.0)
    bottom = np.clip(R - (x[:, 2] - platen[P_Z_BOTTOM]), 0, None) * kw
    top = np.clip(R - (platen[P_Z_TOP] - x[:, 2]), 0, None) * kw
    forces = solver.platens.read()
    assert np.count_nonzero(bottom) > 1 and np.count_nonzero(top) > 1
    assert forces["force_bottom_n"] == pytest.approx(bottom.sum(), rel=1e-12)
    assert forces["force_top_n"] == pytest.approx(top.sum(), rel=1e-12)


def test_servo_holds_a_force_target():
    positions, box = lattice()
    d = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    i, j = np.nonzero(np.triu(d < 2.1 * R, 1))
    spec = make_specimen(positions, np.full(len(positions), R), bonds=np.stack([i, j], 1), box=box)
    model = Model.build(spec, Material(bond_radius_ratio=1.0), "cpu")
    state = State.from_model(model)
    solver = Solver(model, state)
    target = 2e-8                                                  # [N]
    solver.platens.set_servo(target, gain_m_per_s_per_n=5e7, max_speed_m_s=2.0)
    solver.run(8000)          # (held much longer, the bonded cubic lattice buckles: it is a mechanism)
    forces = [0.5 * sum(solver.platens.read()[k] for k in ("force_bottom_n", "force_top_n"))]
    for _ in range(20):
        solver.run(50)
        f = solver.platens.read()
        forces.append(0.5 * (f["force_bottom_n"] + f["force_top_n"]))
    assert np.mean(forces) == pytest.approx(target, rel=0.05)
