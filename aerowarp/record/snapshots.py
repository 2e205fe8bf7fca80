"""Off-screen pictures with pyvista (EGL or OSMesa; no display needed): the specimen at given
strains (thesis Figs 27 and 28) and a structure on its own (Fig. 23).

Spheres are drawn at their radii and coloured by state (:mod:`colors`); detached particles are
drawn in red and slightly enlarged so they stand out; the platens are grey slabs. The camera is
fixed by the first frame, so snapshots of one run compare pixel for pixel.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from . import colors
from .base import BACKBONE, DEAD_END, DETACHED, UNBONDED, Frame, Recorder
from .options import snapshot_name
from .scene_geometry import platen_boxes_m, roller_cylinders_m

NM_PER_M = 1e9
DETACHED_SCALE = 1.25      # detached spheres are drawn 25 % larger
VIEW_DIRECTION = (1.0, -1.6, 0.45)  # camera direction from the specimen: front right, slightly above
WINDOW_SIZE = (900, 1100)  # [pixels] width, height: the specimen is twice as tall as wide


def _pyvista():
    import pyvista

    pyvista.OFF_SCREEN = True
    return pyvista


def sphere_mesh(positions_m: np.ndarray, radii_m: np.ndarray, state: np.ndarray, resolution: int = 14):
    """One PolyData of spheres [nm] at ``positions_m`` with ``radii_m`` and per-vertex RGB by state."""
    pv = _pyvista()
    state = np.asarray(state)
    radii = np.asarray(radii_m, dtype=np.float64) * NM_PER_M * np.where(state == DETACHED, DETACHED_SCALE, 1.0)
    cloud = pv.PolyData(np.asarray(positions_m, dtype=np.float64) * NM_PER_M)
    cloud["diameter"] = 2.0 * radii
    cloud["rgb"] = colors.state_colors(state)
    sphere = pv.Sphere(radius=0.5, theta_resolution=resolution, phi_resolution=resolution)
    return cloud.glyph(scale="diameter", orient=False, geom=sphere)


def _legend(plotter, state: np.ndarray) -> None:
    """One coloured line per state present, with its count, below the title in the upper left corner."""
    names = {BACKBONE: "backbone", DEAD_END: "dead end", DETACHED: "detached", UNBONDED: "unbonded"}
    present = [code for code in names if np.any(state == code)]
    height = plotter.window_size[1]
    for row, code in enumerate(present):
        plotter.add_text(f"{names[code]}: {int(np.sum(state == code))}", position=(12, height - 60 - 24 * row), font_size=11,
                         color=np.array(colors.STATE_RGB[code]) / 255)


def _fitted_camera(meshes, window_size) -> list:
    """The oblique front camera (from +x, -y, slightly above; z up) that pyvista fits to ``meshes``:
    (position, focal point, view up)."""
    pv = _pyvista()
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    for mesh in meshes:
        plotter.add_mesh(mesh)
    plotter.view_vector(VIEW_DIRECTION, viewup=(0.0, 0.0, 1.0))
    plotter.reset_camera()
    camera = plotter.camera_position
    plotter.close()
    return camera


def _frame_meshes(frame: Frame) -> list:
    """Spheres and the fixture of a frame [nm]: platen boxes, or roller cylinders."""
    pv = _pyvista()
    meshes = [sphere_mesh(frame.positions_m, frame.radii_m, frame.particle_state)]
    if frame.rollers_m is not None:
        centres, radii, length = roller_cylinders_m(frame)
        return meshes + [pv.Cylinder(center=c * NM_PER_M, direction=(0.0, 1.0, 0.0), radius=r * NM_PER_M,
                                     height=length * NM_PER_M, resolution=48) for c, r in zip(centres, radii)]
    centres, half = platen_boxes_m(frame)
    for c, h in zip(centres * NM_PER_M, half * NM_PER_M):
        meshes.append(pv.Box((c[0] - h[0], c[0] + h[0], c[1] - h[1], c[1] + h[1], c[2] - h[2], c[2] + h[2])))
    return meshes


def render_frame(frame: Frame, out_path: Path, camera=None, window_size=WINDOW_SIZE, title: str | None = None) -> Path:
    """Draw one frame (spheres by state, platens) to a PNG at ``out_path``; returns the path."""
    pv = _pyvista()
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    plotter.set_background("white")
    state = np.asarray(frame.particle_state)
    spheres, *platens = _frame_meshes(frame)
    plotter.add_mesh(spheres, scalars="rgb", rgb=True, smooth_shading=True, specular=0.3)
    for platen in platens:
        plotter.add_mesh(platen, color=np.array(colors.PLATEN_RGB) / 255, opacity=0.85)
    _legend(plotter, state)
    plotter.add_text(title or f"strain {100 * frame.strain:.0f} %  (step {frame.step})", font_size=12,
                     color="black", position="upper_left")
    plotter.camera_position = camera or _fitted_camera([spheres, *platens], window_size)
    plotter.screenshot(str(out_path))
    plotter.close()
    return Path(out_path)


class SnapshotRecorder(Recorder):
    """Writes ``snapshot_XXX.png`` into ``out_dir`` at the first step whose strain reaches each of
    ``strains`` [1] (``XXX`` is the strain in per cent), with one camera for all of them."""

    def __init__(self, out_dir: Path, strains: Sequence[float], window_size=WINDOW_SIZE):
        super().__init__(at_strains=strains)
        self.out_dir = Path(out_dir)
        self.window_size = tuple(window_size)
        self.camera = None
        self.written: dict[float, Path] = {}

    def start(self, frame: Frame) -> None:
        self.camera = _fitted_camera(_frame_meshes(frame), self.window_size)

    def frame(self, frame: Frame) -> None:
        for strain in self.at_strains:
            if strain not in self.written and frame.strain >= strain:
                path = self.out_dir / snapshot_name(strain)
                self.written[strain] = render_frame(frame, path, self.camera, self.window_size)

    def finish(self, frame: Frame, summary: Mapping) -> None:
        missing = [s for s in self.at_strains if s not in self.written]
        if missing:
            print(f"aerowarp: no snapshot at strain {', '.join(f'{s:g}' for s in missing)}: "
                  f"the run ended at strain {frame.strain:.4g}", file=sys.stderr)


def structure_states(structure) -> np.ndarray:
    """Particle states of a bare structure: backbone, dead end (outside the largest 2-edge-connected
    component, ``graph.dead_ends``) or unbonded (no contact)."""
    from ..structure.graph import dead_ends, structure_contacts

    n = len(structure.radii)
    contacts = structure.contacts if structure.contacts is not None and len(structure.contacts) else structure_contacts(structure)
    found = dead_ends(n, contacts)
    state = np.full(n, BACKBONE, np.int8)
    state[np.asarray(found.outside_backbone, bool)] = DEAD_END
    state[np.asarray(found.isolated, bool)] = UNBONDED
    return state


def render_structure(structure, out_path: Path, window_size=(1000, 1000), title: str | None = None) -> Path:
    """Draw a structure (thesis Fig. 23): spheres at their radii, backbone and dead ends coloured,
    the periodic cell as a wire box. Writes a PNG to ``out_path``."""
    pv = _pyvista()
    state = structure_states(structure)
    plotter = pv.Plotter(off_screen=True, window_size=list(window_size))
    plotter.set_background("white")
    plotter.add_mesh(sphere_mesh(structure.positions, structure.radii, state), scalars="rgb", rgb=True,
                     smooth_shading=True, specular=0.3)
    box = np.asarray(structure.box, dtype=np.float64) * NM_PER_M
    cell = pv.Box((0, box[0], 0, box[1], 0, box[2]))
    plotter.add_mesh(cell, style="wireframe", color="black", line_width=1)
    _legend(plotter, state)
    plotter.add_text(title or f"{len(state)} particles, cell {' x '.join(f'{b:.0f}' for b in box)} nm",
                     font_size=12, color="black", position="upper_left")
    plotter.camera_position = _fitted_camera([cell], window_size)
    plotter.screenshot(str(out_path))
    plotter.close()
    return Path(out_path)
