"""Geometry shared by the 3D views (rerun, pyvista, VTK): the platens as boxes, the rollers of a
three-point bend as cylinders along y."""

from __future__ import annotations

import numpy as np

from .base import Frame


def platen_boxes_m(frame: Frame) -> tuple[np.ndarray, np.ndarray]:
    """Centres (2,3) [m] and half sizes (2,3) [m] of the bottom and top platens.

    Each is a thin slab (3 % of the specimen's height or width) lying outside the specimen,
    against its face at ``frame.platens_z_m``; laterally it covers ``frame.box_m`` and the 1st to
    99th percentile of the particles' lateral extent (a free specimen bulges; a few balls flung far
    away do not stretch the platens), centred on the particles."""
    positions = np.asarray(frame.positions_m, dtype=np.float64).reshape(-1, 3)
    radii = np.asarray(frame.radii_m, dtype=np.float64).reshape(-1)
    box = np.asarray(frame.box_m, dtype=np.float64)
    if len(positions):
        lo = np.percentile(positions[:, :2], 1.0, axis=0) - radii.mean()
        hi = np.percentile(positions[:, :2], 99.0, axis=0) + radii.mean()
        centre_xy, width = 0.5 * (lo + hi), np.maximum(hi - lo, box[:2])
    else:
        centre_xy, width = box[:2] / 2, box[:2]
    bottom, top = (float(z) for z in frame.platens_z_m)
    thickness = 0.03 * max(top - bottom, box[0], box[1])
    half = np.array([width[0] / 2, width[1] / 2, thickness / 2])
    centres = np.array([[*centre_xy, bottom - thickness / 2], [*centre_xy, top + thickness / 2]])
    return centres, np.vstack([half, half])


def roller_cylinders_m(frame: Frame) -> tuple[np.ndarray, np.ndarray, float]:
    """Centres (k,3) [m], radii (k,) [m] and the common length [m] of a frame's rollers: cylinders along y,
    10 % longer than the specimen is wide, centred on it."""
    rollers = np.asarray(frame.rollers_m, dtype=np.float64).reshape(-1, 3)
    width = float(np.asarray(frame.box_m, dtype=np.float64)[1])
    centres = np.column_stack([rollers[:, 0], np.full(len(rollers), 0.5 * width), rollers[:, 1]])
    return centres, rollers[:, 2], 1.1 * width


def fixture_corners_m(frame: Frame) -> np.ndarray:
    """Points (2k,3) [m] bounding the loading fixture: the platens, or the rollers."""
    if frame.rollers_m is not None:
        centres, radii, length = roller_cylinders_m(frame)
        half = np.column_stack([radii, np.full(len(radii), 0.5 * length), radii])
    else:
        centres, half = platen_boxes_m(frame)
    return np.vstack([centres - half, centres + half])
