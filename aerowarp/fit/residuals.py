"""Residual blocks, their noise model and whitening: the statistics shared by compare, diagnose and add-effect.

A *block* is one compared quantity of one test: a curve (stress against strain, or another observable
against strain) or a scalar feature (modulus, strength, failure strain). Its noise is a Gaussian
process: per-point standard deviation sigma_i [unit of the quantity] and, along a curve, an
exponential (Ornstein-Uhlenbeck) correlation exp(-|x_i - x_j| / l) in the path coordinate x
(cumulative |strain change|), which is what neighbouring points of a specimen-to-specimen deviation
look like. ``whiten`` maps a residual r to L^-1 r with L L^T = Sigma, so that pure noise becomes
independent N(0, 1) entries: chi^2 = |L^-1 r|^2 then follows a chi^2 law with as many degrees of
freedom as points.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np
from scipy.linalg import cho_factor, solve_triangular

MIN_CORRELATION_LENGTH = 1e-9


@dataclasses.dataclass
class Block:
    """One compared quantity of one test.

    ``x``: path coordinate [1] of each point (cumulative |strain change|; empty meaning for features),
    ``strain``: strain [1] of each point, ``measured``: the measured values, ``sigma``: noise of
    (measured - model) per point, in the quantity's unit, ``corr_length``: correlation length [1]
    along ``x`` (0: independent points), ``labels``: regime (curves) or feature name of each point.
    """

    test_id: str
    quantity: str
    kind: str            # "curve" or "feature"
    x: np.ndarray
    strain: np.ndarray
    measured: np.ndarray
    sigma: np.ndarray
    corr_length: float
    labels: np.ndarray
    scale: float         # the block's magnitude [unit] for relative errors: max |measured|
    noise_source: str = "stated"
    shift_fraction: float = 0.0   # share [1] of the noise variance that is one level shift of the whole curve
    replicate_deviations: np.ndarray | None = None   # (n, points): each replicate minus the replicate mean [unit]
    data_sigma: np.ndarray | None = None   # without replicate curves: std [unit] of the measured value (stated or feature std/sqrt(n))
    data_dof: float = math.inf             # degrees of freedom [1] behind data_sigma (inf: stated, n - 1: a feature's std)

    @property
    def n(self) -> int:
        return int(self.measured.size)

    def data_variance(self) -> np.ndarray:
        """Variance [unit^2] of the measured value per point: the replicates' scatter / n, or ``data_sigma``^2;
        ``sigma``^2 when neither is known."""
        deviations = self.replicate_deviations
        if deviations is not None and len(deviations) > 1:
            count = len(deviations)
            return np.sum(np.asarray(deviations, float) ** 2, axis=0) / ((count - 1) * count)
        return np.asarray(self.data_sigma if self.data_sigma is not None else self.sigma, float) ** 2

    def covariance(self) -> np.ndarray:
        """Sigma = D C D: C_ij = (1 - f) exp(-|x_i - x_j| / l) + f, f the level-shift share (identity when l = 0)."""
        sigma = np.asarray(self.sigma, float)
        if self.corr_length <= MIN_CORRELATION_LENGTH or self.n == 1:
            return np.diag(sigma ** 2)
        dx = np.abs(self.x[:, None] - self.x[None, :])
        f = float(np.clip(self.shift_fraction, 0.0, 0.95))
        return sigma[:, None] * ((1.0 - f) * np.exp(-dx / self.corr_length) + f) * sigma[None, :]

    def cholesky(self) -> np.ndarray:
        """Lower Cholesky factor of the covariance, with a 1e-9 relative jitter for coincident points."""
        cov = self.covariance()
        jitter = 1e-9 * float(np.mean(np.diag(cov)))
        factor, _ = cho_factor(cov + jitter * np.eye(self.n), lower=True)
        return np.tril(factor)


class Whitener:
    """Whitens stacked block vectors: one Cholesky factor per block, computed once."""

    def __init__(self, blocks: list[Block]):
        self.blocks = blocks
        self.factors = [block.cholesky() for block in blocks]
        self.sizes = [block.n for block in blocks]

    def __call__(self, per_block: list[np.ndarray]) -> np.ndarray:
        """L^-1 v for each block's vector v (same order as the blocks), stacked."""
        parts = [solve_triangular(factor, np.asarray(v, float), lower=True) for factor, v in zip(self.factors, per_block)]
        return np.concatenate(parts) if parts else np.zeros(0)

    def block(self, index: int, vector: np.ndarray) -> np.ndarray:
        """L_b^-1 v for block ``index`` alone."""
        return solve_triangular(self.factors[index], np.asarray(vector, float), lower=True)

    def matrix(self, columns: list[list[np.ndarray]]) -> np.ndarray:
        """Columns (each a list of per-block vectors) whitened into an (N, K) matrix."""
        if not columns:
            return np.zeros((sum(self.sizes), 0))
        return np.column_stack([self(column) for column in columns])


def split_blocks(vector: np.ndarray, blocks: Sequence[Block]) -> list[np.ndarray]:
    """``vector`` cut into the blocks' lengths, in order."""
    out, start = [], 0
    for block in blocks:
        out.append(vector[start:start + block.n])
        start += block.n
    return out


def stack_blocks(per_block: Sequence[np.ndarray]) -> np.ndarray:
    """One vector of the blocks' vectors end to end (:func:`split_blocks` undone)."""
    return np.concatenate([np.asarray(v, float) for v in per_block]) if per_block else np.zeros(0)


def path_coordinate(strain) -> np.ndarray:
    """Cumulative |strain change| [1] from the first point: equals the strain on a monotonic curve."""
    eps = np.asarray(strain, float)
    if eps.size == 0:
        return eps
    return np.concatenate([[0.0], np.cumsum(np.abs(np.diff(eps)))]) + eps[0]


def correlation_length_from_deviations(x: np.ndarray, deviations: np.ndarray) -> float:
    """Correlation length [1] of replicate deviations (rows: replicates, on the common grid ``x``), from
    the lag-1 autocorrelation rho: l = -dx / ln(rho) for an exponential correlation."""
    dev = np.asarray(deviations, float)
    if dev.ndim != 2 or dev.shape[1] < 3 or x.size < 3:
        return 0.0
    dx = float(np.median(np.diff(x)))
    num = float(np.sum(dev[:, 1:] * dev[:, :-1]))
    den = float(np.sum(dev ** 2))
    if den <= 0 or dx <= 0:
        return 0.0
    rho = float(np.clip(num / den, 1e-3, 0.999))
    return -dx / np.log(rho)


def smooth_positive(values: np.ndarray, floor: float) -> np.ndarray:
    """A running-median-then-mean smoothing of a noise profile, floored at ``floor``."""
    from scipy.ndimage import median_filter, uniform_filter1d
    values = np.asarray(values, float)
    if values.size >= 5:
        width = max(3, values.size // 15)
        values = uniform_filter1d(median_filter(values, size=width, mode="nearest"), size=width, mode="nearest")
    return np.maximum(values, floor)


def shift_fraction_from_deviations(deviations: np.ndarray) -> float:
    """Share [1] of replicate deviation variance (rows: replicates, normalised) that is a level shift of the whole curve."""
    dev = np.asarray(deviations, float)
    if dev.ndim != 2 or dev.shape[1] < 3:
        return 0.0
    total = float(np.mean(dev ** 2))
    level = float(np.mean(np.mean(dev, axis=1) ** 2))
    return level / total if total > 0 else 0.0


@dataclasses.dataclass(frozen=True)
class VarianceTerm:
    """One independent source of noise in the residual r = measured - model: Cov(r) gains R^T R.

    ``rows``: (m, N) stacked raw-unit rows (e.g. replicate deviations scaled by 1/sqrt(n (n - 1)), so that
    R^T R is the covariance of the mean of n specimens); ``dof``: the degrees of freedom [1] of the estimate
    (math.inf for a stated, known covariance); ``source``: what it is, in words; ``of_model``: the model's own
    structure seeds make it (a chance offset of the model mean, shared by every dataset compared with that model).
    """

    rows: np.ndarray
    dof: float
    source: str = ""
    of_model: bool = False


def mean_deviation_term(deviations: np.ndarray, source: str, of_model: bool = False) -> VarianceTerm | None:
    """The term of the mean of n specimens from their deviations D (n, N) from that mean: Cov = D^T D / (n (n - 1)), n - 1 dof
    (``of_model``: as :class:`VarianceTerm`)."""
    dev = np.asarray(deviations, float)
    n = dev.shape[0]
    if n < 2:
        return None
    return VarianceTerm(dev / math.sqrt(n * (n - 1)), float(n - 1), source, of_model)


def satterthwaite(parts: np.ndarray, dofs: np.ndarray) -> tuple[float, float]:
    """(V, nu): the variance V = sum v_t of independent estimated parts v_t [unit^2] with nu_t dof each, and
    its Welch-Satterthwaite effective dof nu = V^2 / sum (v_t^2 / nu_t) (inf when every part is known)."""
    parts, dofs = np.asarray(parts, float), np.asarray(dofs, float)
    total = float(parts.sum())
    finite = np.isfinite(dofs)
    denominator = float(np.sum(parts[finite] ** 2 / dofs[finite])) if finite.any() else 0.0
    return total, (total ** 2 / denominator if denominator > 0 else math.inf)
