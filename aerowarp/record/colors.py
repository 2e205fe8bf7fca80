"""Colours shared by the rerun stream, the snapshots and the figures, so that a state looks the same
everywhere. RGB in 0..255."""

from __future__ import annotations

import numpy as np

from .base import BACKBONE, DEAD_END, DETACHED, PARTICLE_STATE_NAMES, UNBONDED

#: particle state -> RGB: backbone steel blue, dead end amber, detached red, unbonded light grey.
STATE_RGB = {
    BACKBONE: (70, 120, 180),
    DEAD_END: (240, 170, 40),
    DETACHED: (220, 30, 40),
    UNBONDED: (190, 190, 190),
}
#: broken-bond mode -> RGB.
MODE_RGB = {"tension": (230, 60, 200), "shear": (30, 200, 220)}
MODE_IDS = {"tension": 0, "shear": 1}
PLATEN_RGB = (120, 120, 120)
DETACHMENT_RGB = (255, 90, 0)
BOND_COLORMAP = "plasma"  # bond stress over strength, 0 (dark) .. 1 (yellow, about to break)


def state_colors(state: np.ndarray) -> np.ndarray:
    """(N,) state codes -> (N,3) uint8 RGB."""
    table = np.array([STATE_RGB[k] for k in range(len(PARTICLE_STATE_NAMES))], dtype=np.uint8)
    return table[np.clip(np.asarray(state, dtype=np.int64), 0, len(table) - 1)]


def stress_ratio_colors(ratio: np.ndarray) -> np.ndarray:
    """(B,) bond stress over strength [1] -> (B,3) uint8 RGB on :data:`BOND_COLORMAP`, clipped to [0, 1]."""
    from matplotlib import colormaps

    values = np.clip(np.nan_to_num(np.asarray(ratio, dtype=np.float64)), 0.0, 1.0)
    return (colormaps[BOND_COLORMAP](values)[:, :3] * 255).astype(np.uint8)


def mode_colors(modes) -> np.ndarray:
    """Break modes ('tension'/'shear') -> (K,3) uint8 RGB."""
    return np.array([MODE_RGB.get(m, (0, 0, 0)) for m in modes], dtype=np.uint8).reshape(-1, 3)
