"""Cyclic compression: hysteresis energy, recovered and permanent strain per cycle (thesis §6.1, Fig. 17)."""

import numpy as np
import pytest

from aerowarp.lab import cyclic

E = 100e6


def record():
    """Cycle 1 elastic to 0.02 and back; cycle 2 elastic-perfectly-plastic (σ_y = 4 MPa) to 0.2, unload with E."""
    up1 = np.linspace(0.0, 0.02, 21)
    down1 = up1[::-1][1:]
    up2 = np.linspace(0.0, 0.2, 201)[1:]
    s_up2 = np.minimum(E * up2, 4e6)
    permanent = 0.2 - 4e6 / E
    down2 = np.linspace(0.2, permanent, 41)[1:]
    strain = np.concatenate([up1, down1, up2, down2])
    stress = np.concatenate([E * up1, E * down1, s_up2, E * (down2 - permanent)])
    return strain, stress, permanent


def test_cycles_known_answers():
    strain, stress, permanent = record()
    found = cyclic.cycles(strain, stress)
    assert len(found) == 2
    first, second = found
    assert first.strain_peak == pytest.approx(0.02)
    assert first.hysteresis_energy_j_m3 == pytest.approx(0.0, abs=1e-6)
    assert first.recovery_fraction == pytest.approx(1.0)
    assert first.permanent_strain == pytest.approx(0.0)
    # elastic-plastic loop: work in minus elastic return = σ_y (ε_peak − σ_y/E) ... exactly σ_y · permanent
    assert second.hysteresis_energy_j_m3 == pytest.approx(4e6 * permanent, rel=1e-9)
    assert second.permanent_strain == pytest.approx(permanent)
    assert second.recovered_strain == pytest.approx(4e6 / E)
    assert second.stress_peak_pa == pytest.approx(4e6)


def test_noise_does_not_split_a_branch():
    strain, stress, _ = record()
    rng = np.random.default_rng(0)
    jitter = strain + rng.normal(0, 2e-4, strain.size)
    assert len(cyclic.turning_points(jitter)) == len(cyclic.turning_points(strain))
