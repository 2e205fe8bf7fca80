"""Fractal-dimension estimators on synthetic inputs with known answers."""

import numpy as np
import pytest

from aerowarp.errors import InputError
from aerowarp.structure.fractal import FractalFit, correlation_dimension, gyration_dimension

BOX = np.array([1.0, 1.0, 1.0])
RADII = np.full(1, 0.005)  # r_mean = 0.005: the prefactor is per (r / r_mean)^D


def _uniform_on(rng, n, axes):
    """n points uniform along ``axes`` of the periodic unit box, the other coordinates fixed at 0.5."""
    points = np.full((n, 3), 0.5)
    points[:, axes] = rng.random((n, len(axes)))
    return points


@pytest.mark.parametrize("axes, expected", [([0], 1.0), ([0, 1], 2.0), ([0, 1, 2], 3.0)])
def test_correlation_dimension_of_line_plane_volume(axes, expected):
    rng = np.random.default_rng(7)
    points = _uniform_on(rng, 20_000, axes)
    fit = correlation_dimension(points, RADII, BOX, 0.02, 0.1)
    assert isinstance(fit, FractalFit)
    assert fit.dimension == pytest.approx(expected, abs=0.05)
    # uniform density n per unit measure: pairs(<r)/N = n * (measure of the r-ball) -> known prefactor
    ball = {1: 2.0, 2: np.pi, 3: 4.0 / 3.0 * np.pi}[len(axes)]
    assert fit.prefactor == pytest.approx(20_000 * ball * 0.005 ** expected, rel=0.1)
    assert fit.fit_range == (0.02, 0.1) and fit.points == 16 and "periodic" in fit.estimator


def test_correlation_dimension_uses_periodic_images():
    """A plane filling the periodic box: the open-box count loses the neighbours across the edges."""
    rng = np.random.default_rng(3)
    points = _uniform_on(rng, 20_000, [0, 1])
    periodic = correlation_dimension(points, RADII, BOX, 0.02, 0.1, periodic=True)
    open_box = correlation_dimension(points, RADII, BOX, 0.02, 0.1, periodic=False)
    assert periodic.dimension == pytest.approx(2.0, abs=0.01)
    assert periodic.dimension - open_box.dimension > 0.02  # edge loss grows with r: a smaller slope
    assert "open box" in open_box.estimator


def test_gyration_dimension_recovers_a_power_law_history():
    rng = np.random.default_rng(11)
    a, k0, df = 2.0e-9, 1.3, 1.78
    size = rng.integers(2, 3000, 4000).astype(float)
    rg = a * (size / k0) ** (1.0 / df) * np.exp(rng.normal(0.0, 0.05, size.size))  # 5 % scatter in Rg
    fit = gyration_dimension(np.column_stack([size, rg]), a, min_size=10, max_size=2000)
    assert fit.dimension == pytest.approx(df, abs=0.02)
    assert fit.prefactor == pytest.approx(k0, rel=0.05)
    assert fit.fit_range == (10.0, 2000.0) and "particles" in fit.fit_range_unit
    assert fit.points >= 20


def test_gyration_dimension_default_range_is_up_to_a_quarter_of_the_largest():
    size = np.arange(1, 401, dtype=float)
    fit = gyration_dimension(np.column_stack([size, 1e-9 * size ** 0.5]), 1e-9)
    assert fit.fit_range == (10.0, 100.0)
    assert fit.dimension == pytest.approx(2.0, abs=1e-9) and fit.prefactor == pytest.approx(1.0, rel=1e-9)


def test_bad_fit_inputs_are_refused():
    with pytest.raises(InputError, match="merge_history"):
        gyration_dimension(np.array([[2.0, 1e-9], [3.0, 1.2e-9]]), 1e-9)
    points = np.random.default_rng(0).random((100, 3))
    with pytest.raises(InputError, match="r_min_m"):
        correlation_dimension(points, RADII, BOX, 0.1, 0.05)
    with pytest.raises(InputError, match="r_max_m"):
        correlation_dimension(points, RADII, BOX, 0.1, 0.6)
