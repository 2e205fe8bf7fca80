"""The onset of damage: the strain and stress at which 2 % of the bonds have broken."""

import math

import pytest

from aerowarp.protocols.damage_onset import damage_onset


def test_onset_is_the_kth_break_in_time_with_the_stress_at_its_step():
    # 100 bonds: the onset is the 2nd break in time (step 20), whatever order the events come in.
    steps, strains = [30, 10, 20], [0.03, 0.01, 0.02]
    curve_step, curve_stress = [0, 10, 20, 30, 40], [0.0, 1e6, 3e6, 2e6, 5e6]
    onset = damage_onset(steps, strains, 100, curve_step, curve_stress)
    assert onset == {"damage_onset_strain": 0.02, "damage_onset_stress_pa": 3e6}
    # Between two logged rows the stress is interpolated in the step (valid on unloading branches too).
    assert damage_onset([15, 5], [0.4, 0.1], 100, curve_step, curve_stress)["damage_onset_stress_pa"] == pytest.approx(2e6)


def test_onset_needs_at_least_one_break_and_is_nan_when_not_reached():
    curve_step, curve_stress = [0, 10], [0.0, 1e6]
    assert damage_onset([5], [0.5], 10, curve_step, curve_stress)["damage_onset_strain"] == 0.5   # ceil(0.2) = 1 bond
    assert all(math.isnan(v) for v in damage_onset([5], [0.5], 100, curve_step, curve_stress).values())
    assert all(math.isnan(v) for v in damage_onset([], [], 0, curve_step, curve_stress).values())
