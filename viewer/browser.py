"""A pyvista browser with a strain slider: a result's VTK frames (``aerowarp run ... --vtk DIR``),
or a single structure file. Interactive where a display exists; :func:`build_browser` also works
off-screen, which is how the tests drive the slider."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from aerowarp.errors import InputError
from aerowarp.record.snapshots import sphere_mesh, structure_states


def vtk_frames(folder: Path) -> list[tuple[float, Path]]:
    """``(strain [1], particles .vtp)`` pairs from ``particles.pvd`` in ``folder`` or any folder below it."""
    folder = Path(folder)
    collections = sorted(folder.rglob("particles.pvd")) if folder.is_dir() else []
    if not collections:
        raise InputError(str(folder), None, "holds no VTK frames (particles.pvd)",
                         "run 'aerowarp run SCENE --out DIR --vtk frames' to record frames, or give a structure .npz")
    pvd = collections[0]
    entries = [(float(node.get("timestep")), pvd.parent / node.get("file")) for node in ET.parse(pvd).iter("DataSet")]
    return sorted(entries, key=lambda e: e[0])


def _frame_mesh(path: Path):
    import pyvista as pv

    particles = pv.read(path)
    return sphere_mesh(np.asarray(particles.points), np.asarray(particles["radius_m"]), np.asarray(particles["state"]),
                       resolution=10)


def build_browser(source: Path, off_screen: bool = False):
    """A pyvista Plotter showing ``source`` (a structure ``.npz``, or a folder with VTK frames) and,
    for frames, a strain slider. Returns ``(plotter, show_strain)``: ``show_strain(strain)`` moves
    to the last frame at or below ``strain`` [1] (the slider calls it)."""
    import pyvista as pv

    source = Path(source)
    if not source.exists():
        raise InputError(str(source), None, "not found", "give a structure .npz or a result folder")
    plotter = pv.Plotter(off_screen=off_screen, window_size=[900, 1000])
    plotter.set_background("white")
    if source.suffix == ".npz":
        from aerowarp.structure import load_structure

        structure = load_structure(source)
        plotter.add_mesh(sphere_mesh(structure.positions, structure.radii, structure_states(structure)),
                         scalars="rgb", rgb=True, smooth_shading=True)
        return plotter, None
    frames = vtk_frames(source)
    strains = np.array([s for s, _ in frames])
    actor = {"mesh": None}

    def show_strain(strain: float) -> int:
        index = int(np.clip(np.searchsorted(strains, float(strain) + 1e-12, side="right") - 1, 0, len(frames) - 1))
        if actor["mesh"] is not None:
            plotter.remove_actor(actor["mesh"])
        actor["mesh"] = plotter.add_mesh(_frame_mesh(frames[index][1]), scalars="rgb", rgb=True, smooth_shading=True,
                                         reset_camera=False)
        return index

    show_strain(strains[0])
    plotter.reset_camera()
    plotter.add_slider_widget(show_strain, [float(strains[0]), float(strains[-1])], value=float(strains[0]),
                              title="strain [1]", pointa=(0.1, 0.06), pointb=(0.9, 0.06), color="black")
    return plotter, show_strain


def browse(source: Path) -> None:
    """Open the interactive browser (needs a display)."""
    from .rerun_viewer import ViewerUnavailable, has_display

    if not has_display():
        raise ViewerUnavailable("no display for the pyvista browser: use 'aerowarp render' for off-screen pictures")
    plotter, _ = build_browser(source)
    plotter.show()
