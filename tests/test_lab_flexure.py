"""Three-point bending: σ = M c / I, thesis Eq. 5 and Appendix A, bottom-fibre strain."""

import numpy as np
import pytest

from aerowarp.lab import compression, flexure

B, H, L, NU, E = 0.0139, 0.0139, 0.050, 0.18, 170e6


def appendix_a_deflection(load, e=E, b=B, h=H, span=L, nu=NU):
    """δ = ∂U/∂P for U = P²L³/(96EI) + 3P²L/(5AG), G = E/2(1+ν) (Appendix A), by central differences."""
    i, a, g = b * h ** 3 / 12, b * h, e / (2 * (1 + nu))

    def energy(p):
        return p ** 2 * span ** 3 / (96 * e * i) + 3 * p ** 2 * span / (5 * a * g)

    dp = 1e-3 * max(load, 1.0)
    return (energy(load + dp) - energy(load - dp)) / (2 * dp)


def test_second_moment_and_mid_span_stress():
    assert flexure.second_moment_rectangle(B, H) == pytest.approx(B * H ** 3 / 12)
    # M = P L / 4 at mid-span, c = h / 2
    assert flexure.flexural_stress(200.0, L, B, H) == pytest.approx(200.0 * L / 4 * (H / 2) / (B * H ** 3 / 12))
    assert flexure.flexural_stress(200.0, L, B, H) == pytest.approx(3 * 200.0 * L / (2 * B * H ** 2))


def test_appendix_a_bracket_equals_eq5_bracket():
    i, a = B * H ** 3 / 12, B * H
    assert 1 + 576 * i * (1 + NU) / (5 * a * L ** 2) == pytest.approx(flexure.shear_correction(H, L, NU))


def test_beam_with_known_modulus_gives_it_back_through_eq5():
    for load in (10.0, 150.0):
        delta = appendix_a_deflection(load)
        assert flexure.flexural_modulus_eq5(load, delta, L, B, H, NU) == pytest.approx(E, rel=1e-9)


def test_load_deflection_curve_gives_modulus_strength_and_consistent_strain():
    load = np.linspace(0.0, 200.0, 101)
    delta = np.array([appendix_a_deflection(p) for p in load])
    compliance = 5e-7
    strain, stress = flexure.flexure_stress_strain(delta + compliance * load, load, L, B, H, NU, compliance)
    assert flexure.flexural_modulus_from_curve(strain, stress) == pytest.approx(E, rel=1e-9)
    assert flexure.flexural_strength(stress) == pytest.approx(3 * 200.0 * L / (2 * B * H ** 2))
    # bottom-fibre strain = σ / E on a linear beam
    np.testing.assert_allclose(strain[1:] * E, stress[1:], rtol=1e-9)
    assert compression.failure_strain(strain, stress) == pytest.approx(stress[-1] / E)


def test_textbook_shear_coefficient_is_a_quarter_of_the_thesis_one():
    assert flexure.TIMOSHENKO_SHEAR_COEFFICIENT * 4 == pytest.approx(flexure.THESIS_SHEAR_COEFFICIENT)
    # Timoshenko: δ = PL³/48EI + PL/(4 κ G A), κ = 5/6
    i, a, g, p = B * H ** 3 / 12, B * H, E / (2 * (1 + NU)), 100.0
    delta = p * L ** 3 / (48 * E * i) + p * L / (4 * 5 / 6 * g * a)
    got = flexure.flexural_modulus_eq5(p, delta, L, B, H, NU, flexure.TIMOSHENKO_SHEAR_COEFFICIENT)
    assert got == pytest.approx(E, rel=1e-12)
