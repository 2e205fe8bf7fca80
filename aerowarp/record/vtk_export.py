"""VTK export for ParaView: per recorded frame, ``particles_<step>.vtp`` (points with ``radius_m``,
``state``) and ``bonds_<step>.vtp`` (line cells with ``stress_ratio``), all in SI metres, plus
``particles.pvd`` and ``bonds.pvd`` collections whose ``timestep`` is the nominal strain [1], so
ParaView plays them as a time series (open the .pvd; glyph the particles by ``radius_m``)."""

from __future__ import annotations

from pathlib import Path
from typing import Mapping
from xml.sax.saxutils import quoteattr

import numpy as np

from .base import Frame, Recorder


def frame_polydata(frame: Frame):
    """(particles, bonds) pyvista PolyData of a frame, in metres."""
    import pyvista as pv

    positions = np.asarray(frame.positions_m, dtype=np.float64).reshape(-1, 3)
    particles = pv.PolyData(positions)
    particles["radius_m"] = np.asarray(frame.radii_m, dtype=np.float64)
    particles["state"] = np.asarray(frame.particle_state, dtype=np.int8)
    bonds_idx = np.asarray(frame.bonds, dtype=np.int64).reshape(-1, 2)
    lines = np.column_stack([np.full(len(bonds_idx), 2), bonds_idx]).ravel()
    bonds = pv.PolyData(positions, lines=lines if len(bonds_idx) else None)
    if len(bonds_idx):
        bonds.cell_data["stress_ratio"] = np.asarray(frame.bond_stress_ratio, dtype=np.float64)
    return particles, bonds


def write_pvd(path: Path, entries: list[tuple[float, str]]) -> None:
    """A ParaView collection file listing ``(timestep, file name)`` pairs."""
    rows = "\n".join(f'    <DataSet timestep="{t!r}" part="0" file={quoteattr(name)}/>' for t, name in entries)
    Path(path).write_text('<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1">\n  <Collection>\n'
                          f"{rows}\n  </Collection>\n</VTKFile>\n")


class VTKRecorder(Recorder):
    """Writes .vtp files into ``out_dir`` (created at start) every ``every_steps`` [steps]."""

    def __init__(self, out_dir: Path, every_steps: int = 100):
        super().__init__(every_steps=every_steps)
        self.out_dir = Path(out_dir)
        self.entries: list[tuple[float, int]] = []

    def start(self, frame: Frame) -> None:
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.frame(frame)

    def frame(self, frame: Frame) -> None:
        if self.entries and self.entries[-1][1] == frame.step:
            return
        particles, bonds = frame_polydata(frame)
        particles.save(self.out_dir / f"particles_{frame.step:08d}.vtp")
        bonds.save(self.out_dir / f"bonds_{frame.step:08d}.vtp")
        self.entries.append((float(frame.strain), int(frame.step)))

    def finish(self, frame: Frame, summary: Mapping) -> None:
        self.frame(frame)
        for kind in ("particles", "bonds"):
            write_pvd(self.out_dir / f"{kind}.pvd", [(t, f"{kind}_{s:08d}.vtp") for t, s in self.entries])
