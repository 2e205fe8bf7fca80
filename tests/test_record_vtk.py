"""VTK export for ParaView: .vtp particles and bonds per recorded frame, and .pvd collections."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pyvista as pv
from record_synthetic import SyntheticRun

from aerowarp.record.vtk_export import VTKRecorder


def test_frames_read_back_in_paraview_format(tmp_path):
    run = SyntheticRun(steps=40, shape=(3, 3, 4))
    frames = []

    class Keep(VTKRecorder):
        def frame(self, frame):
            frames.append(frame)
            super().frame(frame)

    run.drive([Keep(tmp_path, every_steps=10)])
    entries = [(float(n.get("timestep")), n.get("file")) for n in ET.parse(tmp_path / "particles.pvd").iter("DataSet")]
    assert [f for _, f in entries] == [f"particles_{s:08d}.vtp" for s in (0, 10, 20, 30, 40)]
    assert [t for t, _ in entries] == [run.strain(s) for s in (0, 10, 20, 30, 40)]
    last = {f.step: f for f in frames}[40]
    particles = pv.read(tmp_path / "particles_00000040.vtp")
    np.testing.assert_allclose(particles.points, last.positions_m)
    np.testing.assert_array_equal(particles["state"], last.particle_state)
    bonds = pv.read(tmp_path / "bonds_00000040.vtp")
    assert bonds.n_lines == len(last.bonds)
    np.testing.assert_allclose(bonds.cell_data["stress_ratio"], last.bond_stress_ratio)
    assert (tmp_path / "bonds.pvd").is_file()
