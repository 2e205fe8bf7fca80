"""Three-point bending: the rollers' placement, a bonded lattice beam against Euler-Bernoulli beam
theory, and a DLCA beam through the whole pipeline (summary, events, recording, scene validation)."""

import numpy as np
import pytest
from PIL import Image

from aerowarp.api import simulate
from aerowarp.dem.model import Model
from aerowarp.dem.params import Material
from aerowarp.dem.solver import Solver
from aerowarp.dem.specimen import make_specimen
from aerowarp.dem.state import State
from aerowarp.errors import InputError
from aerowarp.protocols.flexure import NOSE, SUPPORT_LEFT, SUPPORT_RIGHT, Beam, ThreePointBending, beam_of, roller_positions
from aerowarp.protocols.run import run_protocol
from aerowarp.scene import parse_scene

R = 3.75e-9


def test_rollers_just_touch_the_beam_and_a_gap_under_a_support_is_an_error():
    positions = np.array([[0.0, 0.0, 0.0], [4 * R, 0.0, 0.0], [8 * R, 0.0, 0.0], [4 * R, 0.0, 2 * R]])
    radii = np.full(4, R)
    beam = Beam(span_m=8 * R, width_m=2 * R, thickness_m=4 * R, centre_x_m=4 * R)
    rows = roller_positions(positions, radii, beam, roller_radius_m=R)
    assert rows[SUPPORT_LEFT] == pytest.approx([0.0, -2 * R, R])      # right under the first ball
    assert rows[SUPPORT_RIGHT] == pytest.approx([8 * R, -2 * R, R])
    assert rows[NOSE] == pytest.approx([4 * R, 4 * R, R])             # on top of the upper middle ball
    # Off-centre: the support sits as high as it can without overlapping: (r + R)^2 = dx^2 + dz^2.
    off = roller_positions(positions, radii, Beam(7 * R, 2 * R, 4 * R, 4 * R), roller_radius_m=R)
    assert off[SUPPORT_LEFT, 1] == pytest.approx(-np.sqrt((2 * R) ** 2 - (0.5 * R) ** 2))
    with pytest.raises(InputError, match="roller_radius_m"):
        roller_positions(positions, radii, Beam(4 * R, 2 * R, 4 * R, 4 * R), roller_radius_m=0.5 * R)


def lattice_beam(nx=41, ny=3, nz=3):
    grid = np.array([[i, j, k] for i in range(nx) for j in range(ny) for k in range(nz)], float)
    positions = R + 2 * R * grid
    d = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    i, j = np.nonzero(np.triu(d < 2.1 * R, 1))
    return positions, make_specimen(positions, np.full(len(positions), R), bonds=np.stack([i, j], 1),
                                    box=(2 * R * nx, 2 * R * ny, 2 * R * nz))


def test_bonded_lattice_beam_bends_as_euler_bernoulli_predicts():
    # A 41 x 3 x 3 simple cubic beam of parallel bonds (stiff against its contacts, which act in
    # compression only). Supports under columns 4 and 36 (span 64 R), nose over column 20. Beam theory:
    # P / delta = 48 EI / L^3 with EI = sum over the 9 chains of (k_a d z^2 + kn_bar I_b d), k_a = kn_bar pi R^2
    # the bond's axial stiffness, d = 2R the spacing, I_b = pi R^4 / 4. Shear adds ~1 % of deflection here.
    positions, spec = lattice_beam()
    kn_bar = 1e19
    material = Material(bond_kn_pa_per_m=kn_bar, bond_ks_pa_per_m=kn_bar, bond_radius_ratio=1.0, kn_n_per_m=4.0,
                        ks_n_per_m=4.0, bond_tensile_strength_pa=1e12, bond_shear_strength_pa=1e12, mass_scaling=False)
    model = Model.build(spec, material, "cpu")
    beam = beam_of(spec, 64.0 / 82.0)
    state = State.from_model(model, rollers=roller_positions(spec.positions, spec.radii, beam, R))
    solver = Solver(model, state)
    run_protocol(solver, ThreePointBending(beam, (0.001,), 0.2, 200, poisson_ratio=0.0), log_rows=20)
    dz = state.x.numpy()[:, 2] - positions[:, 2]
    bottom = np.isclose(positions[:, 2], R)

    def column(c):
        return dz[bottom & np.isclose(positions[:, 0], R + 2 * R * c)].mean()

    deflection = 0.5 * (column(4) + column(36)) - column(20)      # of the beam itself, without the rollers' indentation
    d = 2 * R
    ei = 3 * (kn_bar * np.pi * R ** 2) * d * (2 * d ** 2) + 9 * kn_bar * np.pi * R ** 4 / 4 * d
    theory = 48 * ei / beam.span_m ** 3
    _, _, _, _, fz = solver.rollers.read().T
    nose, supports = fz[NOSE], -(fz[SUPPORT_LEFT] + fz[SUPPORT_RIGHT])
    print(f"P/delta: nose {nose / deflection:.4g}, supports {supports / deflection:.4g}, beam theory {theory:.4g} N/m")
    assert nose / deflection == pytest.approx(theory, rel=0.04)
    assert supports / deflection == pytest.approx(theory, rel=0.04)


BEAM_SCENE = {"name": "tiny_beam",
              "structure": {"particles": 440, "box_m": [1.8e-7, 4.5e-8, 4.5e-8], "seed": 2},
              "material": {"bond_kn_pa_per_m": 1e19, "bond_ks_pa_per_m": 1e19, "friction": 0.1, "kn_n_per_m": 50.0,
                           "ks_n_per_m": 14.0, "bond_tensile_strength_pa": 5e6, "bond_shear_strength_pa": 5e6},
              "protocol": {"kind": "flexure", "target_strain": 0.03, "platen_speed_m_s": 10.0, "log_rows": 60}}


def test_dlca_beam_in_three_point_bending_end_to_end():
    result = simulate(parse_scene(BEAM_SCENE, "tiny_beam.toml"))
    s, curve = result.summary, result.curve
    assert s["flexural_modulus_pa"] == s["modulus_pa"] > 0
    assert s["flexural_strength_pa"] == pytest.approx(np.max(curve["stress_pa"]))
    assert s["span_m"] == pytest.approx(0.8 * 1.8e-7) and s["width_m"] == pytest.approx(4.5e-8)
    assert curve["strain"][-1] == pytest.approx(0.03, abs=1e-4)
    assert np.all(np.isnan(curve["lateral_strain"]))
    breaks = [e for e in result.events if e["kind"] == "bond_break"]
    assert s["bonds_broken"] == len(breaks) > 0
    strains = [e["strain"] for e in breaks]
    assert min(strains) > 0 and strains == sorted(strains)          # the bending strain of the step they broke on
    assert s["damage_onset_strain"] > 0 and s["loading_strain_rate_per_s"] > 0


def test_flexure_needs_free_sides_and_a_bending_strain():
    with pytest.raises(InputError, match="lateral"):
        parse_scene({**BEAM_SCENE, "protocol": {**BEAM_SCENE["protocol"], "lateral": "periodic"}}, "beam.toml")
    with pytest.raises(InputError, match="target_strain.*compression default"):
        parse_scene({**BEAM_SCENE, "protocol": {k: v for k, v in BEAM_SCENE["protocol"].items() if k != "target_strain"}},
                    "beam.toml")


def test_recording_and_snapshot_show_the_rollers_and_the_run_is_deterministic(tmp_path):
    from test_record_rerun import rrd_rows

    from aerowarp.record.rerun_recorder import RerunRecorder
    from aerowarp.record.snapshots import SnapshotRecorder

    scene = parse_scene({**BEAM_SCENE, "protocol": {**BEAM_SCENE["protocol"], "target_strain": 0.01}}, "tiny_beam.toml")
    recorders = [RerunRecorder(tmp_path / "bend.rrd", every_steps=2000), SnapshotRecorder(tmp_path, (0.01,), window_size=(300, 240))]
    recorded = simulate(scene, recorders=recorders)
    np.testing.assert_array_equal(simulate(scene).curve["stress_pa"], recorded.curve["stress_pa"])   # deterministic, unrecorded alike
    rows = rrd_rows(tmp_path / "bend.rrd")["specimen/platens"]
    assert rows["rows"] >= 2 and rows["instances"]["Cylinders3D:radii"] == 3 * rows["rows"]
    image = np.asarray(Image.open(tmp_path / "snapshot_001.png").convert("L"))
    assert image.std() > 10.0
