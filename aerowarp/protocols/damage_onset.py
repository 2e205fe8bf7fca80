"""The onset of damage: the strain and stress at which a small fraction of the bonds has broken.

The simulated counterpart of the first acoustic-emission activity of a compression test (Hazzard & Young
2000 count bond breaks as AE events) and of the end of the linear elastic part (thesis §6.1: elastic to
~4 %). Before the first bond breaks, a run does not depend on the bond strength at all (every bond is
still elastic), so the onset is a smooth, monotone function of the strength on one structure: the
feature that pins the bond strength in a calibration, where the stress at 77 % is chaotic in it.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

DAMAGE_ONSET_FRACTION = 0.02
"""Fraction [1] of the initial bonds broken that marks the onset of damage."""


def damage_onset(break_steps: Sequence[int], break_strains: Sequence[float], bonds_initial: int,
                 curve_step, curve_stress_pa, fraction: float = DAMAGE_ONSET_FRACTION) -> dict[str, float]:
    """``damage_onset_strain`` [1] and ``damage_onset_stress_pa`` [Pa] when ``ceil(fraction * bonds_initial)``
    bonds (at least one) have broken: the strain of that break event, and the stress interpolated in the
    step column of the curve at its step (so cyclic runs are read correctly). NaN where too few broke."""
    count = max(math.ceil(fraction * bonds_initial), 1)
    if bonds_initial <= 0 or len(break_steps) < count:
        return {"damage_onset_strain": math.nan, "damage_onset_stress_pa": math.nan}
    order = np.argsort(np.asarray(break_steps), kind="stable")
    step = float(np.asarray(break_steps, float)[order[count - 1]])
    strain = float(np.asarray(break_strains, float)[order[count - 1]])
    stress = float(np.interp(step, np.asarray(curve_step, float), np.asarray(curve_stress_pa, float)))
    return {"damage_onset_strain": strain, "damage_onset_stress_pa": stress}
