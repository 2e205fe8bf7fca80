"""The diagnosis's log scale: statistics on asinh(v / (2 s0)), relative errors away from zero, absolute near it."""

from __future__ import annotations

import dataclasses

import numpy as np

from .residuals import Block


LOG_FLOOR_FRACTION = 0.1
"""The floor s0 [1 of a block's scale, max |measured|] of the statistics' log transform g(v) = asinh(v / (2 s0)):
g ~ ln(v / s0) (relative errors) where |v| >> s0, linear (absolute errors of 1 / (2 s0)) near zero stress.

The replicates' mean of g carries their measurement noise through g's curvature (Jensen: a bias g''(v) sigma^2 / 2
that the noise-free model does not share), and where the values are small (unloading, the elastic start of a test
that densifies to 15x its yield stress) that noise is as large as they are: the floor sits above it. With the
hidden-effect benchmark's noise of 2 % of the scale the bias is a third of a point's standard error at a floor of
2 %, near a tenth at 10 % (``tests/test_diagnose.py``; the false alarms it raised: benchmarks/README.md, "Diagnosis")."""


def log_transform(values, floor: float) -> np.ndarray:
    """g(v) = asinh(v / (2 s0)) [1] of values v [unit] with floor s0 [unit]: ln(v / s0) for v >> s0, odd and finite at 0."""
    return np.arcsinh(np.asarray(values, float) / (2.0 * floor))


def log_floor(block: Block) -> float:
    """The floor s0 [unit of the block] of :func:`log_transform`: ``LOG_FLOOR_FRACTION`` of the block's scale."""
    return LOG_FLOOR_FRACTION * block.scale if block.scale > 0 else 1.0


def per_regime_log_linear(values: np.ndarray, labels: np.ndarray) -> np.ndarray:
    """Positive ``values`` replaced by a log-linear trend in each regime: exp of the least-squares line of ln v against
    the point index over the points of that regime label (their geometric mean where a regime has under 4 points)."""
    logs, out = np.log(np.maximum(np.asarray(values, float), 1e-300)), np.empty(np.shape(values))
    index = np.arange(logs.size, dtype=float)
    for label in np.unique(labels):
        at = np.asarray(labels) == label
        out[at] = np.polyval(np.polyfit(index[at], logs[at], 1), index[at]) if at.sum() >= 4 else np.mean(logs[at])
    return np.exp(out)


def log_block(block: Block) -> Block:
    """The block in log units for the statistics (:func:`log_transform`, floor :func:`log_floor`): the measured value is
    the mean of the replicates' g (a geometric mean), their deviations are taken in g, and the working sigma and a
    stated ``data_sigma`` map through dg/dv = 1 / sqrt(v^2 + 4 s0^2) (relative errors [1]); ``scale`` becomes 1.
    The specimen scatter of the 300-particle CI model is multiplicative (one seed 2-4x stiffer than another),
    which g turns roughly additive and symmetric.

    Where the sigma comes from the replicates, the working sigma in g is a log-linear trend in each regime
    (:func:`per_regime_log_linear`): two numbers per regime, which the test directions hardly adapt to the replicates'
    noise they are then tested against. Point by point, they would (weights up where the replicates scatter less by
    chance, and the variance measured along that direction low): on Gaussian replicates
    (benchmarks/segment_calibration.py) the segment t spread 7 % wider than the Student law (4 % with the trend), with
    1.6 times its share beyond |t| > 5 (the law's with the trend). One number per regime holds the law, but drops
    the sigma's trend along the curve, and with it a third of the t of a real effect where the scatter changes by
    decades (the mystery dataset's -196 °C test: 10.0 against 15.1 point by point, 13.6 with the trend)."""
    floor = log_floor(block)
    slope = 1.0 / np.sqrt(np.asarray(block.measured, float) ** 2 + 4.0 * floor ** 2)
    sigma = np.asarray(block.sigma, float) * slope
    if block.replicate_deviations is not None:
        specimens = log_transform(block.measured + np.asarray(block.replicate_deviations, float), floor)
        measured = specimens.mean(axis=0)
        deviations = specimens - measured
        sigma = per_regime_log_linear(sigma, block.labels)
    else:
        measured, deviations = log_transform(block.measured, floor), None
    return dataclasses.replace(block, measured=measured, sigma=sigma, scale=1.0,
                               replicate_deviations=deviations,
                               data_sigma=None if block.data_sigma is None else np.asarray(block.data_sigma, float) * slope,
                               noise_source=f"{block.noise_source}; statistics on asinh(v / {2.0 * floor:.3g})")
