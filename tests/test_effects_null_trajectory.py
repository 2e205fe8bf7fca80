"""Every effect at its null value gives the identical trajectory to the run without it (a real simulation)."""

import numpy as np
import pytest

from aerowarp.api import simulate
from aerowarp.effects import get_effect, list_effects
from aerowarp.scene import parse_scene
from aerowarp.structure.dlca import generate_dlca

SMALL = {"structure": {"particles": 120, "box_m": [6.0e-8, 6.0e-8, 6.0e-8], "seed": 3},
         "material": {"bond_tensile_strength_pa": 5.0e6, "bond_shear_strength_pa": 5.0e6},
         "protocol": {"kind": "compression", "target_strain": 0.15, "log_rows": 60, "platen_step_m": 2.0e-11,
                      "strain_rate_per_s": 0.35, "temperature_c": -196.0}}


@pytest.mark.slow
def test_null_effects_leave_the_trajectory_identical():
    plain = parse_scene(SMALL, "null.toml")
    structure = generate_dlca(plain.structure)
    reference = simulate(plain, structure=structure)
    nulls = {e.name: {e.strength: e.null} for e in list_effects()}
    with_nulls = parse_scene(SMALL | {"effects": nulls}, "null.toml")
    run = simulate(with_nulls, structure=structure)
    for column in ("strain", "stress_pa", "intact_bonds", "lateral_strain"):
        np.testing.assert_array_equal(run.curve[column], reference.curve[column])
    assert len(run.events) == len(reference.events)
    # and an effect off null does change it (the test can fail)
    rate = get_effect("rate_dependent_bonds")
    moved = simulate(parse_scene(SMALL | {"effects": {rate.name: {rate.strength: rate.probe}}}, "on.toml"), structure=structure)
    assert not np.array_equal(moved.curve["stress_pa"], reference.curve["stress_pa"])
