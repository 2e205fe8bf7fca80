"""A candidate effect's signature and how far to trust it.

A signature is the seed mean, over K structure seeds, of the change in the model's predictions when the effect moves
off null (per block: one test's curve of one observable, or a feature). Its seeds' deviations measure its own noise:
how much of it is signal (:func:`signature_reliability`), whether a residual follows it beyond that noise
(:func:`signature_alignment`), the share of each block that is the effect's (:func:`block_shrinkage`), and the noise
a fitted signature leaves in the residual (:func:`fitted_signature_term`). Used by :mod:`aerowarp.fit.diagnose`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np
from scipy import stats

from .residuals import VarianceTerm, Whitener, mean_deviation_term, stack_blocks


@dataclasses.dataclass(frozen=True)
class Candidate:
    """A candidate effect for the linear diagnosis: its signature (per-block raw change at unit coefficient)
    and the coefficient bounds (coefficient 1 = the probe strength, 0 = null)."""

    name: str
    signature: list[np.ndarray]
    bounds: tuple[float, float] = (0.0, math.inf)
    shows_in: tuple[str, ...] = ()
    meaning: str = ""
    seed_deviations: list[list[np.ndarray]] | None = None
    """Per signature seed, its change minus the seed-mean ``signature`` (per block): the signature's own noise."""
    structural: bool = False
    """The effect changes the structure: per seed its strength selects a discrete set of particles or bonds."""


def beyond(candidate: Candidate, coefficient: float) -> Candidate:
    """``candidate`` once it is in the model at ``coefficient`` [probe strengths]: the same signature, its bounds
    shifted so that it can only take the model to its physical range (more of it, or less down to null)."""
    low, high = candidate.bounds
    return dataclasses.replace(candidate, bounds=(low - coefficient, high - coefficient))


MIN_SIGNATURE_RELIABILITY = 2.0
"""|signature|^2 over its expected squared seed noise [1] below which the design cannot resolve the effect (less
than half of the measured signature is signal): a change that only decorrelates the DEM trajectory (chaos)
gives ~1, whatever its size."""


RELIABILITY_TARGET = 4.0
"""Signature reliability [1] below which step 2 measures a candidate's signature on more seeds: of a seed-mean
signature with reliability R a fraction (R - 1) / R of the power is signal, so its direction is off the true one by
cos^2 = (R - 1) / R (R = 2: 45 degrees, 4: 30 degrees), and doubling its seeds takes R to 2 R - 1."""


def seeds_for_reliability(seeds: int, reliability: float, target: float, most: int) -> int:
    """The further seeds [1] that take a seed-mean signature of reliability R on K ``seeds`` to ``target``: R - 1 is
    signal over noise power, and the noise power of a mean falls as 1 / K, so K' = K (target - 1) / (R - 1); at most
    ``most`` (signal only a little above its noise may never get there), none where R already reaches it."""
    if reliability >= target:
        return 0
    if reliability <= 1.0:
        return int(most)
    return int(min(most, math.ceil(seeds * (target - 1.0) / (reliability - 1.0)) - seeds))


def seed_mean_noise(deviations: np.ndarray) -> float:
    """tr Cov(m) [the signature's units squared] of a seed-mean signature m from its K >= 2 seeds' deviations d_s (rows,
    or one projection per seed): sum_s |d_s|^2 / (K (K - 1))."""
    k = len(deviations)
    return float(np.sum(deviations ** 2)) / (k * (k - 1))


def signature_reliability(projected_signature: np.ndarray, projected_deviations: np.ndarray | None) -> float:
    """R = |m|^2 / tr Cov(m) [1] of a seed-mean signature m from the K seeds' deviations d_s (rows, whitened and
    projected like m; :func:`seed_mean_noise`). R ~ 1 when m is seed noise only; inf without deviations."""
    if projected_deviations is None or len(projected_deviations) < 2:
        return math.inf
    noise = seed_mean_noise(projected_deviations)
    return float(projected_signature @ projected_signature) / noise if noise > 0 else math.inf


def signature_alignment(projected_signature: np.ndarray, projected_residual: np.ndarray,
                        projected_deviations: np.ndarray | None, sided: int = 0) -> dict:
    """Is a seed-mean signature m aligned with this residual z beyond what its own seed noise gives?
    t = m . z / sqrt(z^T Cov(m) z), Cov(m) = sum_s d_s d_s^T / (K (K - 1)) from the K seeds' deviations d_s,
    Student t with K - 1 dof (its p-value one-sided towards ``sided`` = +1 / -1, two-sided for 0). The
    signature seeds are disjoint from the data's and the model's, so under "m is seed noise only" m . z has
    mean 0 and that variance whatever z is: a large residual matched by a noisy signature whose signal part
    it follows passes, one it matches only by the noise's chance alignment does not."""
    if projected_deviations is None or len(projected_deviations) < 2:
        return {"t": math.inf, "p": 0.0}
    k = len(projected_deviations)
    variance = seed_mean_noise(projected_deviations @ projected_residual)
    if variance <= 0.0:
        return {"t": math.inf, "p": 0.0}
    t = float(projected_signature @ projected_residual) / math.sqrt(variance)
    law = stats.t(k - 1)
    return {"t": t, "p": float(2.0 * law.sf(abs(t))) if sided == 0 else float(law.sf(sided * t))}


def block_shrinkage(candidate: Candidate, whiten: Whitener) -> np.ndarray:
    """Per-block factors w_b [1] of a candidate's seed-mean signature m: w_b = max(0, 1 - tr Cov(m_b) / |m_b|^2), each
    block whitened, tr Cov(m_b) from the K seeds' deviations (:func:`seed_mean_noise`): the positive-part James-Stein
    estimate of the share of the block's measured change that is the effect's and not seed noise (the Wiener filter E[s_true | m] with a per-block prior of the size the
    block shows beyond its noise). A block in which the effect only decorrelates the DEM trajectory (rolling
    resistance in a compression to 30 %, bond plasticity's yield far from the broken-bond curve) gets ~0: it would add
    seed noise to the test direction, and none of the effect's signal. All ones without deviations."""
    if candidate.seed_deviations is None or len(candidate.seed_deviations) < 2:
        return np.ones(len(candidate.signature))
    factors = []
    for index, change in enumerate(candidate.signature):
        power = float(np.sum(whiten.block(index, change) ** 2))
        noise = seed_mean_noise(np.vstack([whiten.block(index, seed[index]) for seed in candidate.seed_deviations]))
        factors.append(max(0.0, 1.0 - noise / power) if power > 0.0 else 0.0)
    return np.array(factors)


def scaled_blocks(per_block: Sequence[np.ndarray], factors: np.ndarray) -> list[np.ndarray]:
    """Each block's vector times its factor."""
    return [w * np.asarray(v, float) for w, v in zip(factors, per_block)]


def shrunk(candidate: Candidate, factors: np.ndarray) -> Candidate:
    """``candidate`` with its signature and seed deviations scaled block by block by ``factors`` (:func:`block_shrinkage`)."""
    return dataclasses.replace(candidate, signature=scaled_blocks(candidate.signature, factors),
                               seed_deviations=None if candidate.seed_deviations is None else
                               [scaled_blocks(seed, factors) for seed in candidate.seed_deviations])


def fitted_signature_term(candidate: Candidate, coefficient: float) -> VarianceTerm | None:
    """The noise a fitted candidate leaves in the residual (step 7): its signature is a mean over K signature seeds,
    s = s_true + e, so with the effect really present at coefficient a the residual carries a s_true, and what fitting
    s leaves of it, a (s_true - s) = -a e, is the signature's seed noise times a (K - 1 dof; None without seeds).
    It is independent of the data's and the model seeds' noise (other specimens, other seeds)."""
    if candidate.seed_deviations is None or len(candidate.seed_deviations) < 2 or coefficient == 0.0:
        return None
    stacked = np.vstack([stack_blocks(deviation) for deviation in candidate.seed_deviations])
    return mean_deviation_term(coefficient * stacked, f"signature of {candidate.name}: {stacked.shape[0]} seeds x {coefficient:.3g}")
