"""Diagnosis: where the model fails and which candidate effect would fix it, ranked by the error it removes.

Method (linear, with common random numbers):

0. the statistics run on g(v) = asinh(v / (2 s0)) of every compared value v (stress [Pa], a feature),
   s0 = 10 % of the block's scale (:mod:`aerowarp.fit.log_scale`): g ~ ln v, so a residual is a
   relative error [1] (positive: measured above the model) and the multiplicative seed scatter of a small specimen
   becomes roughly additive and symmetric, while measurement noise of a few per cent of the scale, where it is
   as large as the values, stays in g's linear range; replicates and model seeds are averaged in g (geometric means),
   signatures and sensitivities are per-seed changes of g. The error tables (relative RMS error per test
   and regime, chi^2 per point) stay in raw units, the fitted coefficients applied to the raw changes;
1. the model is the mean over K structure seeds (``model_seeds``); the residual r = measured mean -
   model mean of every compared block (curves and features) is whitened with a *working* covariance
   (the blocks' sigma, a log-linear trend per regime where replicates give it (:func:`~aerowarp.fit.log_scale.log_block`),
   correlation length and level-shift share): z = L^-1 r. The working covariance only chooses the test directions;
   the noise itself is *measured*;
2. base-parameter sensitivities J_b (finite differences of the model in each base parameter) and each
   candidate's signature s_k (the change of the model when the effect moves from null to its probe
   strength), each a per-seed change on S *other* structure seeds (``signature_seeds``, default K; common
   random numbers within a signature) and averaged, whitened. The signatures' seeds are disjoint from the model's of step 1:
   an effect that decorrelates the DEM trajectory (chaos) carries the base runs' seed noise into its
   signature with a minus sign, and on the same seeds that noise would correlate with the residual's
   and bias every t upwards (false positives on data with nothing hidden). A signature whose reliability
   (step 4) is below ``RELIABILITY_TARGET`` is measured again on further seeds, disjoint from both, as many as
   should take it to that target (:func:`extension_counts`; at most ``SIGNATURE_SEED_FACTOR`` times its seeds), and
   averaged over all its seeds: which ones, and how many, is decided from the model's runs alone, never from the
   residual.
   Each block (test and quantity) of a signature is then shrunk by its positive-part James-Stein factor
   (:mod:`aerowarp.fit.signatures`, ``block_shrinkage``): a test in which the effect only decorrelates the
   trajectory would add its seed noise, and none of the effect's signal, to the direction the candidate is tested
   and sized along. Whether
   the design resolves a candidate at all (step 4) is asked of its signature as measured;
3. what re-tuning the base parameters could absorb is projected out: P = I - Q Q^T with Q an
   orthonormal basis of span(J_b);
4. a candidate is *resolvable* when its projected signature is larger than its own seed noise
   (``signature_reliability`` >= ``MIN_SIGNATURE_RELIABILITY``), or when the residual follows it further than
   that noise could (``signature_alignment``: u . z against z^T Cov(u) z, Student t on the signature seeds,
   Bonferroni over the candidates): a change that only decorrelates the DEM trajectory has a seed-mean signature
   of pure noise, which a large residual can match by chance, so an unresolvable candidate is reported but never
   named, while a real effect measured with more seed noise than signal (bond plasticity in a load-bearing
   model) is named when the data follow its signal part; each resolvable candidate is tested along its own
   projected signature u = P s_k: t = u . z / sqrt(Var(u . z)),
   where Var(u . z) is the sum over the independent noise sources actually observed (each test's
   replicate deviations, all its quantities together, since they are the same specimens', n - 1 dof; the K
   model seeds' deviations, K - 1 dof; stated noise, known),
   with the Welch-Satterthwaite effective dof; the p-value is one-sided where the null is a bound
   (every built-in effect), adjusted for the number of candidates tested by single-step min-P
   (:func:`~aerowarp.fit.multiplicity.min_p_adjusted`, the candidates' t statistics jointly Gaussian with
   the correlation the measured noise gives them: their signatures mostly point the same way, where
   Bonferroni would count each as an independent chance). Its best coefficient a_k is clipped to the
   physical bounds, and its "t^2 drop" is the chi^2 it removes in units of the measured noise. The candidates
   are ranked by their drops, and the first gives its place to another significant one that explains what it
   does and more: significant once the first is fitted, while the first is not once that one is
   (:func:`encompassing_first`; the noise after a fit counts the fitted signature's seed noise, as in step 7);
5. candidates whose drops differ by less than ``ambiguity_chi2``, or than twice the noise's spread of that
   difference (:func:`~aerowarp.fit.verdict.drop_difference_sd`), and whose projected signatures point
   the same way, or of which neither is significant once the other is fitted, form an ambiguity group; the extra
   test that separates two of them is a test design in which one shows and the other does not;
6. residual segments: in each (test, regime) segment the level and the Legendre slope, curvature and
   cubic of what the fit leaves (fixed directions, the fitted columns projected out) are t-tested the
   same way, Bonferroni over all segments;
7. verdict: the best candidate (the first-ranked, or where that one leaves a significant segment the next
   significant one that leaves none and takes what the first explains, :func:`complete_first`) when it is
   significant and no segment stays significant after it is added (those segments' noise counts the
   candidate's own signature noise times its fitted coefficient, :func:`fitted_signature_term`: what fitting a
   noisy signature leaves of a real effect); "unexplained residual in regime X" (or "in feature X") when a
   segment (X its regime) stays significant after the best candidate, or is significant after the base re-tune
   while no candidate is; else "no significant missing effect", naming the candidates the design cannot resolve
   and, from their ``shows_in``, the tests the dataset lacks in which they would show. A named candidate whose
   size the first-order model cannot predict (beyond ``FIRST_ORDER_REACH`` probe strengths, or a predicted error
   that rises) is flagged, and one whose fitted size is below ``FIRST_ORDER_FLOOR`` probe strengths is not named
   at all (a secant signature from null to the probe says nothing about a threshold effect at a few per cent of
   it); an "unexplained residual" verdict says whether any candidate could explain its segment within that reach
   (``candidates_on_segment``): if none can, the missing mechanism acts on that quantity
   (:mod:`aerowarp.fit.verdict`); one left after the best candidate (or, where none was significant, beside the
   top-ranked one, :func:`leftover_candidate`) that the candidate alone explains there, at about its size over all
   the data, and (where it was left after it) that more of the candidate leaves insignificant
   (:func:`~aerowarp.fit.verdict.leftover_after_more`), is that effect sized a little off by the first-order model,
   or a weak effect whose evidence lies mostly in that segment, and names it
   (:func:`~aerowarp.fit.verdict.same_effect_leftover`; an unexplained verdict counts against the false-positive
   rate as much as a named one) where the candidate's signature is trusted to size it
   (:func:`signature_trusted`, as in step 8: a structural candidate's partly seed-noise signature is not; lubricated
   platens, outside the library, were so blamed on pruning dead ends); where it is not, the verdict names the
   candidate, why its signature is not trusted, and the fix (:func:`untrusted_leftover_note`). The family-wise
   false-positive rate is at most ``alpha + guard_alpha`` (candidates, then segments);
8. refinement: a verdict that leaves a residual after its best candidate (unexplained, or named with a leftover)
   whose best candidate was fitted more than ``REFINE_TOLERANCE``
   away from where its signature was measured (the probe at first) is not trusted yet: if that signature is
   reliable (``REFINE_MIN_RELIABILITY``), or aligned and not structural (a structural one would only be re-drawn,
   a second chance for the candidate), it is
   re-measured as the secant from null to its fitted strength on the same seeds and steps 3-7
   repeat (at most ``MAX_REFINEMENTS`` times). A strong effect whose response is not linear in its strength
   (densification stiffening at twice its probe) is then named instead of leaving its own curvature as an
   "unexplained" residual; a mechanism outside the library stays unexplained however its nearest candidate is sized;
9. a leftover too noisy to size: where the verdict stays "unexplained" because its leftover candidate's signature is
   not trusted (step 7's fix, more seeds), that candidate is measured on further seeds, disjoint from all the
   others (``extension_seeds_of``), as many as should take its R to ``LEFTOVER_RELIABILITY_TARGET`` (the seed-mean
   noise power falls as 1 / K, :func:`~aerowarp.fit.signatures.seeds_for_reliability`; at most
   ``LEFTOVER_SEED_FACTOR`` times its seeds), and steps 3-8 repeat once (:func:`measure_leftover_again`): pruning
   dead ends' densification leftover (R 6.2 on 8 seeds, then 22 seeds) is then named. The residual chooses which
   signature is measured better, never what the new seeds show, and the old seeds stay in the mean: a better
   measurement, not a re-draw;
10. the fitted model simulated: where the verdict still leaves a residual "unexplained" after a significant best
   candidate, that residual is the first-order model's prediction, which neither the candidate's response beyond its
   secant nor its interplay with the base re-tune enters. The fitted model itself (the base re-tuned with the
   candidate, the candidate at its fitted strength) is simulated on the model's seeds and steps 3-7 repeat on what it
   leaves, its own seeds' scatter the model noise (:func:`check_on_fitted_model`). Where that leaves nothing
   significant, or asks for more or less of the same candidate, the candidate is named: a densification stiffening
   whose fit put a lateral-strain curvature in the first-order residual is. Where it leaves a residual, or names
   another candidate, the verdict stays, with what the fitted model leaves.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Sequence

import numpy as np
from scipy import stats

from .error_measures import ERROR_TABLES, overall_error, regime_errors
from .multiplicity import min_p_adjusted
from .log_scale import LOG_FLOOR_FRACTION, log_block, log_floor, log_transform
from .residuals import Block, VarianceTerm, Whitener, mean_deviation_term, satterthwaite, split_blocks, stack_blocks
from .signatures import (MIN_SIGNATURE_RELIABILITY, RELIABILITY_TARGET, Candidate, beyond, block_shrinkage, fitted_signature_term,
                         scaled_blocks, seeds_for_reliability, shrunk, signature_alignment, signature_reliability)
from .verdict import (FIRST_ORDER_FLOOR, ambiguity_groups, complete_note, decide, encompassing_note,
                      leftover_after_more, loading_note, reach_note, same_effect_leftover, segment_fit, sizing_note,
                      verdict_on_fitted_model)

DEFAULT_ALPHA = 0.025
"""Family-wise level [1] at which a library candidate is named (min-P over the candidates, step 4)."""
DEFAULT_GUARD_ALPHA = 0.01
"""Level [1] of the tests that guard a verdict against what the library cannot explain or the design cannot
measure: the residual segments (step 6, Bonferroni), whose significance sends the user beyond the library, and a
noisy signature's alignment (step 4). With nothing missing a verdict names something (an effect or a residual)
in at most ``DEFAULT_ALPHA + DEFAULT_GUARD_ALPHA`` of the data sets, a third of the 10 % a hidden-effect proof
allows (benchmarks/README.md, Diagnosis)."""
DEFAULT_AMBIGUITY_CHI2 = 4.0
DEFAULT_EXPLAINED_FRACTION = 0.5
SEGMENT_DEGREE = 3
"""Highest Legendre degree of the residual shapes tested in each (test, regime) segment."""


REFINE_TOLERANCE = 0.1
"""Relative distance [1] between a candidate's fitted coefficient and the one its signature was measured at beyond
which step 8 re-measures the signature."""
REFINE_MIN_RELIABILITY = 10.0
"""Signature reliability [1] (:func:`signature_reliability`) below which step 8 does not re-measure a structural
candidate (:attr:`Candidate.structural`): with more than a tenth of its power in seed noise, re-measuring an effect
whose strength selects a discrete set of particles (pruning dead ends) draws a new set, a second chance for the
candidate rather than a better secant. A law's signature, continuous in its strength, is re-measured below it too
when the residual follows it beyond its own noise (:func:`signature_alignment`)."""
MAX_REFINEMENTS = 2
"""Re-measurements of the best candidate's signature (step 8) at most."""
LEFTOVER_RELIABILITY_TARGET = 1.5 * REFINE_MIN_RELIABILITY
"""Signature reliability [1] step 9 measures a leftover candidate's signature to (its seeds' expected effect; with a
margin over the trust threshold, since the reliability measured on the new seeds scatters about it)."""
LEFTOVER_SEED_FACTOR = 3
"""Step 9 measures a leftover candidate's signature on at most this many times its seeds [1]."""
SIGNATURE_SEED_FACTOR = 6
"""Step 2 measures a noisy candidate's signature on at most this many times its signature seeds [1]: rolling
resistance's (reliability ~1.4 on 16 seeds at 1600 particles, a signal of 0.03 of one seed's noise power) is
resolvable (reliability 2) from about 36 seeds on (benchmarks/README.md, Diagnosis)."""


def signature_trusted(row: dict) -> bool:
    """Whether a candidate's signature (its report ``row``) is trusted to size it beyond its fit over all the data:
    reliable (:data:`REFINE_MIN_RELIABILITY`), or aligned with the residual if the candidate is not structural."""
    return row["signature_reliability"] >= REFINE_MIN_RELIABILITY or (row["signature_aligned"] and not row["structural"])


def encompassing_first(rows: list[dict], given, alpha: float) -> list[dict]:
    """Step 4's ranking: ``rows`` with their first candidate A, if significant, replaced by another significant one
    B that explains what A does and more: ``given(b, a)`` (the t-test of b once a is fitted) is significant at
    ``alpha`` for B given A and not for A given B. Both rows then carry the test under "given" ({"effect", "t",
    "p"}), and B's names A under "encompasses". Ranked alone, a candidate whose signature overlaps the hidden
    effect's and reaches further (rolling resistance beside granular hardening) can come first; fitted after the
    hidden one, it adds nothing."""
    if not rows or not rows[0]["significant"]:
        return rows
    lead = rows[0]
    for other in rows[1:]:
        if not other["significant"]:
            continue
        other_given_lead, lead_given_other = given(other, lead), given(lead, other)
        if other_given_lead["p"] < alpha <= lead_given_other["p"]:
            lead["given"] = {"effect": other["effect"], "t": lead_given_other["t"], "p": lead_given_other["p"]}
            other["given"] = {"effect": lead["effect"], "t": other_given_lead["t"], "p": other_given_lead["p"]}
            other["encompasses"] = lead["effect"]
            return [other] + [row for row in rows if row is not other]
    return rows


def complete_first(rows: list[dict], segments_after_of, given, guard_alpha: float) -> tuple[list[dict], list[dict] | None]:
    """Step 7's choice among the significant candidates: where the first, A, leaves a significant residual segment
    (``segments_after_of(row)``: step 6 once the base and that row are fitted; corrected p < ``guard_alpha``) and another
    significant one, B (in rank order), leaves none and takes what A explains (A once B is fitted,
    ``given(a, b)``, not significant at ``guard_alpha``), B comes first: one effect that explains all of the data
    before one that leaves a residual. Without the second condition a weak B whose fit spreads A's signal thinly
    over many segments, none significant alone, would pass for complete. B's row then carries A and the segment A
    left under "complete_over". Returns (rows, the segments after the first; None where no candidate is
    significant)."""
    if not rows or not rows[0]["significant"]:
        return rows, None
    first = segments_after_of(rows[0])
    if not first or first[0]["p_corrected"] >= guard_alpha:
        return rows, first
    for other in rows[1:]:
        if not other["significant"]:
            continue
        segments = segments_after_of(other)
        if (not segments or segments[0]["p_corrected"] >= guard_alpha) and given(rows[0], other)["p"] >= guard_alpha:
            other["complete_over"] = {"effect": rows[0]["effect"], "t": rows[0]["t"], "segment": first[0]}
            return [other] + [row for row in rows if row is not other], segments
    return rows, first


def leftover_candidate(verdict: dict, rows: Sequence[dict]) -> dict | None:
    """The candidate (report row) an "unexplained residual" could be more of (step 7): the best candidate it was left
    after, or, where no candidate was significant, the top-ranked one if it could be named at all (resolvable, at
    or above the first-order floor, lowering chi^2)."""
    if verdict.get("partial_candidate") is not None:
        return next((row for row in rows if row["effect"] == verdict["partial_candidate"]), None)
    top = rows[0] if rows else None
    if top is not None and top["resolvable"] and abs(top["coefficient"]) >= FIRST_ORDER_FLOOR and top["chi2_drop"] > 0:
        return top
    return None


def untrusted_leftover_note(verdict: dict, fits: dict[str, dict[str, float]], row: dict, leftover: dict | None) -> str:
    """What an "unexplained residual" verdict says where the leftover rule (step 7) would have named the candidate
    ``row`` but its signature is not trusted to size it (:func:`signature_trusted`): the candidate, why, and the fix
    (more seeds, which step 9 gives it once: the note stays where even they leave it untrusted); "" where the rule would
    not have named it."""
    named = same_effect_leftover(verdict, fits, row, leftover)
    if named is verdict:
        return ""
    why = "it changes the structure" if row["structural"] else "the residual does not follow it beyond its seed noise"
    return (f"; {row['effect']} alone would explain {named['leftover_explained_fraction']:.0%} of it at "
            f"{named['leftover_coefficient']:.2g} probe strengths, but its signature is too noisy to size it there "
            f"(reliability {row['signature_reliability']:.2g}, below {REFINE_MIN_RELIABILITY:g}, and {why}): diagnose "
            "with more --signature-seeds to measure it on more seeds")


def needs_refinement(row: dict, measured_at: float) -> bool:
    """Whether step 8 re-measures a candidate (its report ``row``) whose signature is the secant to ``measured_at``
    [probe strengths]: fitted more than :data:`REFINE_TOLERANCE` away from it, at or above the first-order floor,
    with a trusted signature (:func:`signature_trusted`)."""
    coefficient = float(row["coefficient"])
    return (coefficient >= FIRST_ORDER_FLOOR and abs(coefficient - measured_at) > REFINE_TOLERANCE * measured_at
            and signature_trusted(row))


def orthonormal_basis(matrix: np.ndarray, rtol: float = 1e-8) -> np.ndarray:
    """Orthonormal basis (N, rank) of the column span of ``matrix`` (SVD, dropping singular values < rtol*max)."""
    if matrix.size == 0 or matrix.shape[1] == 0:
        return np.zeros((matrix.shape[0], 0))
    u, s, _ = np.linalg.svd(matrix, full_matrices=False)
    keep = s > rtol * (s.max() if s.size else 0.0)
    return u[:, keep]


def project_out(basis: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """(I - Q Q^T) v for a vector or the columns of a matrix."""
    if basis.shape[1] == 0:
        return vectors
    return vectors - basis @ (basis.T @ vectors)


def bounded_coefficient(projected_signature: np.ndarray, projected_residual: np.ndarray,
                        bounds: tuple[float, float]) -> tuple[float, float]:
    """(a, chi^2 drop) of the least-squares coefficient of one signature, clipped to ``bounds``."""
    norm2 = float(projected_signature @ projected_signature)
    if norm2 <= 1e-300:
        return 0.0, 0.0
    dot = float(projected_signature @ projected_residual)
    a = float(np.clip(dot / norm2, bounds[0], bounds[1]))
    return a, max(0.0, 2.0 * a * dot - a * a * norm2)


def drop_p_value(drop: float, bounds: tuple[float, float]) -> float:
    """P(chi^2 drop >= ``drop`` | no missing effect): one-sided (half chi^2_1) when the null is a bound."""
    one_sided = bounds[0] == 0.0 or bounds[1] == 0.0
    if drop <= 0.0:
        return 1.0
    p = float(stats.chi2.sf(drop, 1))
    return 0.5 * p if one_sided else p


class NoiseEstimate:
    """The variance of a linear statistic u . z of the whitened residual z, from the noise terms actually observed.

    Each :class:`~aerowarp.fit.residuals.VarianceTerm` (replicate deviations of a test, the model's own
    structure seeds, a stated covariance) is whitened once; Var(u . z) = sum_t |R_t u|^2, with the
    Welch-Satterthwaite effective degrees of freedom. Without terms the working covariance is taken as
    the truth (Var = |u|^2, infinite dof): the linear-model case of ``tests/test_diagnose.py``.
    """

    def __init__(self, whiten: Whitener, blocks: Sequence[Block], terms: Sequence[VarianceTerm] | None):
        self.terms = list(terms or [])
        self.rows = [np.vstack([whiten(split_blocks(row, blocks)) for row in term.rows]) for term in self.terms]
        self.dofs = np.array([term.dof for term in self.terms], float)

    def parts(self, u: np.ndarray) -> np.ndarray:
        """Each term's part |R_t u|^2 of Var(u . z), in the terms' order."""
        return np.array([float(np.sum((rows @ u) ** 2)) for rows in self.rows])

    def variance(self, u: np.ndarray) -> tuple[float, float]:
        """(Var(u . z), effective dof)."""
        if not self.terms:
            return float(u @ u), math.inf
        return satterthwaite(self.parts(u), self.dofs)

    def model_share(self, u: np.ndarray) -> float:
        """The fraction [1] of Var(u . z) that the model's own structure seeds make (the terms ``of_model``): a chance
        offset of the model mean that every dataset compared with this model shares."""
        parts = self.parts(u)
        total = float(parts.sum())
        return float(sum(part for part, term in zip(parts, self.terms) if term.of_model) / total) if total > 0 else 0.0

    def correlation(self, directions: Sequence[np.ndarray]) -> np.ndarray:
        """The correlation matrix [1] of the statistics u_k . z for the ``directions`` u_k under the noise."""
        u = np.vstack(directions)
        covariance = sum(projected.T @ projected for projected in (rows @ u.T for rows in self.rows)) if self.terms else u @ u.T
        scale = np.sqrt(np.clip(np.diag(covariance), 1e-300, None))
        return covariance / np.outer(scale, scale)

    def t_test(self, u: np.ndarray, z: np.ndarray, sided: int = 0) -> dict:
        """t = u . z / sqrt(Var(u . z)) and its p-value: two-sided (``sided`` 0), or one-sided towards +1 / -1."""
        variance, dof = self.variance(u)
        if variance <= 1e-300:
            return {"t": 0.0, "dof": dof, "p": 1.0}
        t = float(u @ z) / math.sqrt(variance)
        law = stats.norm if not math.isfinite(dof) else stats.t(max(dof, 1.0))
        p = float(2.0 * law.sf(abs(t))) if sided == 0 else float(law.sf(sided * t))
        return {"t": t, "dof": dof, "p": p}


def residual_segments(blocks: Sequence[Block], whiten: Whitener, basis: np.ndarray, z: np.ndarray,
                      noise: NoiseEstimate) -> list[dict]:
    """Two-sided t-tests of what ``basis`` (re-tuned base parameters, a fitted candidate) leaves in each
    (test, regime) segment: its level and, on a curve of 8+ points, its Legendre slope, curvature and cubic
    along the segment's strain, each a fixed direction
    (the generalised least-squares contrast of that shape) with the part ``basis`` absorbs projected out."""
    sizes = [b.n for b in blocks]
    out = []
    for k, block in enumerate(blocks):
        for label in np.unique(block.labels):
            mask = block.labels == label
            shapes = [("level", mask.astype(float))]
            if block.kind == "curve" and mask.sum() >= 8 and np.ptp(block.strain[mask]) > 0:
                lo, hi = float(block.strain[mask].min()), float(block.strain[mask].max())
                unit = 2.0 * (block.strain - lo) / (hi - lo) - 1.0
                for degree, name in ((1, "slope"), (2, "curvature"), (3, "cubic"))[:SEGMENT_DEGREE]:
                    shapes.append((name, np.where(mask, np.polynomial.legendre.legval(unit, [0.0] * degree + [1.0]), 0.0)))
            for shape, vector in shapes:
                per_block = [np.zeros(n) for n in sizes]
                per_block[k] = vector
                raw_u = whiten(per_block)
                u = project_out(basis, raw_u)
                if float(u @ u) < 1e-6 * float(raw_u @ raw_u):
                    continue   # the base parameters absorb this shape entirely
                out.append({"test": block.test_id, "quantity": block.quantity, "regime": str(label), "shape": shape,
                            "points": int(mask.sum()), **noise.t_test(u, z)})
    m = max(len(out), 1)
    for row in out:
        row["p_corrected"] = min(1.0, row["p"] * m)
    return sorted(out, key=lambda row: row["p"])


def _column_matrix(columns: dict[str, list[np.ndarray]], names: Sequence[str], n_points: int) -> np.ndarray:
    """(n_points, len(names)) matrix of the stacked, unwhitened per-block columns ``columns[name]``."""
    return np.column_stack([stack_blocks(columns[name]) for name in names]) if names else np.zeros((n_points, 0))


def segment_fits(verdict: dict, blocks: Sequence[Block], retuned: Sequence[np.ndarray],
                 candidates: Sequence[Candidate]) -> dict[str, dict[str, float]]:
    """{candidate: :func:`~aerowarp.fit.verdict.segment_fit`} on the verdict's failing (test, quantity, regime) segment,
    in the statistics' units after the base re-tune."""
    for k, (block, r) in enumerate(zip(blocks, retuned)):
        if (block.test_id, block.quantity) == (verdict["test"], verdict["quantity"]):
            mask = block.labels == verdict["regime"]
            return {c.name: segment_fit(r[mask], np.asarray(c.signature[k], float)[mask], c.bounds) for c in candidates}
    return {}


@dataclasses.dataclass(frozen=True)
class RawView:
    """The same comparison in the quantities' own units, for the user-facing error tables when the statistics
    run on transformed values (:func:`log_block`): raw blocks, residuals (measured - model), base columns
    {parameter: per-block change per unit step} and candidate signatures {effect: per-block change at coefficient 1}."""

    blocks: list[Block]
    residual: list[np.ndarray]
    base_columns: dict[str, list[np.ndarray]]
    signatures: dict[str, list[np.ndarray]]


CANDIDATE_TABLES = ("regimes", "features", "tests")
"""The error tables (:data:`~aerowarp.fit.error_measures.ERROR_TABLES` keys) a candidate's row reports the fit's effect on."""


def linear_diagnosis(blocks: Sequence[Block], residual: Sequence[np.ndarray], base_columns: dict[str, list[np.ndarray]],
                     candidates: Sequence[Candidate], alpha: float = DEFAULT_ALPHA, guard_alpha: float = DEFAULT_GUARD_ALPHA,
                     ambiguity_chi2: float = DEFAULT_AMBIGUITY_CHI2, explained_fraction: float = DEFAULT_EXPLAINED_FRACTION,
                     designs_present: Sequence[str] = (), variance_terms: Sequence[VarianceTerm] | None = None,
                     raw: RawView | None = None) -> dict:
    """The diagnosis report (JSON-ready) from residuals, base sensitivities and candidate signatures.

    ``residual``: measured - model per block (the units the statistics run in); ``base_columns``: {base
    parameter: per-block change of the model per unit step}; ``candidates``: signatures; ``variance_terms``:
    the observed noise sources (replicates, model seeds), None to trust the blocks' working covariance;
    ``raw``: the same in raw units for the error tables (None: the statistics' own units). The fitted
    coefficients (candidate, base re-tune) are applied to the raw columns: the same first-order model.
    See the module docstring.
    """
    raw = raw or RawView(list(blocks), list(residual), dict(base_columns), {c.name: c.signature for c in candidates})
    whiten = Whitener(list(blocks))
    noise = NoiseEstimate(whiten, blocks, variance_terms)
    z = whiten(residual)
    n_points = z.size
    base_names = list(base_columns)
    jb = whiten.matrix([base_columns[name] for name in base_names])
    basis = orthonormal_basis(jb)
    rank = basis.shape[1]
    pz = project_out(basis, z)
    total_chi2 = float(z @ z)
    after_base = float(pz @ pz)
    dof = max(n_points - rank, 1)
    segments_base = residual_segments(blocks, whiten, basis, z, noise)
    p_misfit = segments_base[0]["p_corrected"] if segments_base else 1.0

    # The residual after re-tuning the base parameters alone, back in raw units, for "where it fails".
    raw_r = stack_blocks(raw.residual)
    jb_raw = _column_matrix(raw.base_columns, base_names, n_points)
    delta_base = np.linalg.lstsq(jb, z, rcond=None)[0] if base_names else np.zeros(0)
    retuned_raw = raw_r - jb_raw @ delta_base
    errors_now = regime_errors(raw.blocks, raw.residual)
    error_now, error_all_now = overall_error(raw.blocks, raw.residual), overall_error(raw.blocks, raw.residual, observables=True)
    errors_retuned = regime_errors(raw.blocks, split_blocks(retuned_raw, raw.blocks))

    # each signature's estimate (step 2: blocks of seed noise shrunk away) chooses the test direction and sizes the
    # candidate; whether the design resolves it at all is asked of the signature as measured
    factors = {c.name: block_shrinkage(c, whiten) for c in candidates}
    estimates = {c.name: shrunk(c, factors[c.name]) for c in candidates}
    rows = []
    for measured in candidates:
        cand = estimates[measured.name]
        s = whiten(cand.signature)
        ps = project_out(basis, s)
        a, working_drop = bounded_coefficient(ps, pz, cand.bounds)
        sided = 1 if cand.bounds[0] == 0.0 else (-1 if cand.bounds[1] == 0.0 else 0)
        test = noise.t_test(ps, z, sided)
        variance, _ = noise.variance(ps)
        drop = working_drop * float(ps @ ps) / variance if variance > 0 else 0.0
        p = test["p"] if drop > 0 else 1.0
        # joint least squares of base parameters and the candidate, at the bounded coefficient
        s_raw = stack_blocks(scaled_blocks(raw.signatures[cand.name], factors[cand.name]))
        delta = np.linalg.lstsq(jb, z - a * s, rcond=None)[0] if base_names else np.zeros(0)
        fitted_raw = raw_r - a * s_raw - jb_raw @ delta
        errors_after = regime_errors(raw.blocks, split_blocks(fitted_raw, raw.blocks))
        absorbed = 1.0 - float(ps @ ps) / float(s @ s) if float(s @ s) > 0 else 1.0
        ps_measured = project_out(basis, whiten(measured.signature))
        deviations = (None if measured.seed_deviations is None
                      else np.vstack([project_out(basis, whiten(dev)) for dev in measured.seed_deviations]))
        reliability = signature_reliability(ps_measured, deviations)
        alignment = signature_alignment(ps_measured, pz, deviations, sided)
        aligned = alignment["p"] * len(candidates) < guard_alpha   # Bonferroni over the candidates
        resolvable = reliability >= MIN_SIGNATURE_RELIABILITY or aligned
        fixes = {key: sorted(name for name, e in errors_after[key].items()
                             if e["relative_rms"] < 0.8 * errors_retuned[key][name]["relative_rms"])
                 for key in CANDIDATE_TABLES}
        rows.append({
            "effect": cand.name, "meaning": cand.meaning,
            "chi2_drop": drop, "t": test["t"], "dof": test["dof"], "p_value": p,
            "model_noise_share": noise.model_share(ps),
            "coefficient": a, "signature_norm": float(math.sqrt(s @ s)),
            "signature_noise_units": float(math.sqrt(float(ps @ ps) ** 2 / variance)) if variance > 0 else 0.0,
            "absorbed_by_base_fraction": float(absorbed),
            "signature_reliability": reliability, "signature_alignment_t": alignment["t"],
            "signature_seeds": 0 if cand.seed_deviations is None else len(cand.seed_deviations),
            "signature_aligned": bool(aligned), "structural": cand.structural, "resolvable": bool(resolvable),
            "signature_block_weights": {f"{b.test_id}.{b.quantity}": float(w) for b, w in zip(blocks, factors[cand.name])},
            "expected_error_before": error_now,
            "expected_error_after": overall_error(raw.blocks, split_blocks(fitted_raw, raw.blocks)),
            "expected_error_all_before": error_all_now,
            "expected_error_all_after": overall_error(raw.blocks, split_blocks(fitted_raw, raw.blocks), observables=True),
            "base_retune_with": dict(zip(base_names, map(float, delta))),
            **{f"fixes_{key}": names for key, names in fixes.items()},
            **{f"error_after_by_{key[:-1]}": {name: e["relative_rms"] for name, e in errors_after[key].items()}
               for key in CANDIDATE_TABLES},
            "shows_in": list(cand.shows_in), "_ps": ps, "_s": s, "_sided": sided,
        })
    # min-P over every candidate tested; the unresolvable ones are reported, never named (their signature is seed
    # noise, which a large residual can match by chance)
    corrected = (min_p_adjusted([row["p_value"] for row in rows], noise.correlation([row["_ps"] for row in rows]),
                                [row["_sided"] for row in rows]) if rows else [])
    for row, p_corrected in zip(rows, corrected):
        row["p_value_corrected"] = float(p_corrected)
        detected = row["resolvable"] and p_corrected < alpha and row["chi2_drop"] > 0
        row["below_first_order_floor"] = bool(detected and abs(row["coefficient"]) < FIRST_ORDER_FLOOR)
        row["significant"] = bool(detected and not row["below_first_order_floor"])
    rows.sort(key=lambda row: (not row["resolvable"], row["below_first_order_floor"], -row["chi2_drop"]))

    def after(row) -> tuple[np.ndarray, NoiseEstimate]:
        """(basis of the base and ``row``'s signature, the noise once it is fitted: its signature's seed noise too)."""
        term = fitted_signature_term(estimates[row["effect"]], row["coefficient"]) if variance_terms is not None else None
        return (orthonormal_basis(np.column_stack([jb, row["_s"]])),
                noise if term is None else NoiseEstimate(whiten, blocks, [*variance_terms, term]))

    def given(row, fitted) -> dict:
        """The t-test of ``row``'s signature once the base and ``fitted`` are fitted."""
        basis_after, noise_after = after(fitted)
        return noise_after.t_test(project_out(basis_after, row["_s"]), z, row["_sided"])

    def segments_after_of(row) -> list[dict]:
        """The residual segments once the base and ``row`` are fitted (step 6)."""
        basis_after, noise_after = after(row)
        return residual_segments(blocks, whiten, basis_after, z, noise_after)

    rows = encompassing_first(rows, given, alpha)
    rows, segments_after = complete_first(rows, segments_after_of, given, guard_alpha)
    groups = ambiguity_groups(rows, ambiguity_chi2, designs_present, lambda row, fitted: given(row, fitted)["p"] < alpha)
    for row in rows:
        for scratch in ("_ps", "_s", "_sided"):
            row.pop(scratch)
    verdict = decide(rows, groups, segments_base, segments_after, guard_alpha, designs_present)
    verdict["text"] += sizing_note(verdict, rows) + encompassing_note(verdict, rows) + complete_note(verdict, rows)
    if verdict["kind"] == "unexplained":
        def retuned_with(held: Sequence[np.ndarray] | None = None) -> list[np.ndarray]:
            """The residual blocks (statistics' units) once the base is re-tuned with the change ``held`` (per
            block) fixed in the model."""
            held = held or [np.zeros(block.n) for block in blocks]
            delta = np.linalg.lstsq(jb, z - whiten(held), rcond=None)[0] if base_names else np.zeros(0)
            base_change = _column_matrix(base_columns, base_names, n_points) @ delta
            return split_blocks(stack_blocks(residual) - stack_blocks(held) - base_change, blocks)

        fits = segment_fits(verdict, blocks, retuned_with(), candidates)
        verdict["candidates_on_segment"] = fits
        candidate, note = leftover_candidate(verdict, rows), ""
        leftover = None
        if candidate is not None and verdict.get("partial_candidate") == candidate["effect"]:
            # what the candidate leaves at its fitted size, and what more of it explains of that there
            measured = next(c for c in candidates if c.name == candidate["effect"])
            a = float(candidate["coefficient"])
            fitted = retuned_with([a * np.asarray(b, float) for b in estimates[measured.name].signature])
            more = beyond(measured, a)
            leftover = verdict["leftover_after_more"] = leftover_after_more(
                verdict["residual_segment"], segment_fits(verdict, blocks, fitted, [more])[measured.name], guard_alpha)
        if candidate is not None and signature_trusted(candidate):
            verdict = same_effect_leftover(verdict, fits, candidate, leftover)
        elif candidate is not None:
            note = untrusted_leftover_note(verdict, fits, candidate, leftover)
            if note:
                verdict["untrusted_leftover"] = candidate["effect"]
        verdict["text"] += note or reach_note(verdict, fits)
    return {
        "points": n_points, "base_parameters": base_names, "base_rank": rank,
        "chi2": total_chi2, "chi2_after_base_retune": after_base, "dof_after_base_retune": dof,
        "p_misfit_after_base_retune": p_misfit,
        "noise_terms": [{"source": t.source, "dof": t.dof} for t in noise.terms] or ["working covariance taken as known"],
        "residual_segments_after_base_retune": segments_base,
        "residual_segments_after_best_candidate": segments_after or [],
        "base_retune_step": dict(zip(base_names, map(float, delta_base))),
        "errors": errors_now, "errors_after_base_retune": errors_retuned,
        "candidates": rows, "ambiguity_groups": groups, "verdict": verdict,
        "settings": {"alpha": alpha, "guard_alpha": guard_alpha, "ambiguity_chi2": ambiguity_chi2,
                     "explained_fraction": explained_fraction},
    }


def extension_counts(rows: Sequence[dict], most: int) -> dict[str, int]:
    """Step 2 of the module docstring: {effect: further seeds [1]} for every candidate of the report ``rows`` whose
    signature reliability is below :data:`RELIABILITY_TARGET`, as many as should take it there
    (:func:`~aerowarp.fit.signatures.seeds_for_reliability`), at most ``most``. The model's runs alone decide it."""
    counts = {row["effect"]: seeds_for_reliability(int(row["signature_seeds"]), row["signature_reliability"],
                                                   RELIABILITY_TARGET, most) for row in rows}
    return {name: count for name, count in counts.items() if count > 0}


def refine_best_candidate(report: dict, candidates: Sequence[Candidate], linear, remeasure) -> dict:
    """Step 8 of the module docstring: while the verdict leaves a residual after its best candidate (its
    ``partial_candidate``: "unexplained", or named with a leftover of its own shape) and that candidate ``needs_refinement``,
    re-measure that candidate at its fitted coefficient (``remeasure(name, coefficient)`` returns the candidate with
    the secant signature from null to there, per unit coefficient) and re-run ``linear(candidates)``. The report
    returned lists the re-measurements under "refinements" (each with the verdict it replaced)."""
    measured_at = {c.name: 1.0 for c in candidates}
    refinements = []
    for _ in range(MAX_REFINEMENTS):
        verdict = report["verdict"]
        name = verdict.get("partial_candidate")
        row = next((r for r in report["candidates"] if r["effect"] == name), None)
        if row is None or not needs_refinement(row, measured_at[name]):
            break
        coefficient = float(row["coefficient"])
        candidates = [remeasure(name, coefficient) if c.name == name else c for c in candidates]
        refinements.append({"effect": name, "from_probe_strengths": measured_at[name], "to_probe_strengths": coefficient,
                            "verdict_before": verdict["text"]})
        measured_at[name] = coefficient
        report = linear(candidates)
        report["verdict"]["text"] += f" (signature of {name} re-measured at {coefficient:.2g} probe strengths, where the previous fit put it)"
    report["refinements"] = refinements
    return report


def measure_leftover_again(report: dict, candidates: Sequence[Candidate], linear, refine, on_more_seeds) -> dict:
    """Step 9 of the module docstring: where the verdict stays "unexplained" because its leftover candidate's
    signature is not trusted to size it (``untrusted_leftover``), that candidate is measured on the further seeds
    that should take its reliability to :data:`LEFTOVER_RELIABILITY_TARGET` (at most ``LEFTOVER_SEED_FACTOR`` times
    its seeds; ``on_more_seeds(name, count)`` returns it measured on ``count`` more; None: no more seeds) and the
    diagnosis repeats once: ``refine(linear(candidates), candidates)``. The report returned says so under
    "leftover_measured_again" (the effect, its signature seeds, the verdict it replaced); an empty dict where nothing
    was re-measured."""
    name = report["verdict"].get("untrusted_leftover")
    if name is None or on_more_seeds is None:
        return {**report, "leftover_measured_again": {}}
    row = next(r for r in report["candidates"] if r["effect"] == name)
    seeds = int(row["signature_seeds"])
    again = on_more_seeds(name, seeds_for_reliability(seeds, row["signature_reliability"], LEFTOVER_RELIABILITY_TARGET,
                                                      (LEFTOVER_SEED_FACTOR - 1) * seeds))
    candidates = [again if c.name == name else c for c in candidates]
    new = refine(linear(candidates), candidates)
    now = len(again.seed_deviations or ())
    new["verdict"]["text"] += (f" ({name}'s signature measured on {now} seeds: on {seeds} it was too noisy to size "
                               "the residual)")
    new["leftover_measured_again"] = {"effect": name, "signature_seeds": now,
                                      "verdict_before": report["verdict"]["text"]}
    return new


def check_on_fitted_model(report: dict, on_fitted_model) -> dict:
    """Step 10 of the module docstring: where the verdict is "unexplained" after a significant best candidate (its
    ``partial_candidate``), ``on_fitted_model(row)`` simulates the model that candidate's report ``row`` fits (the
    base re-tuned with it, ``row["base_retune_with"]``; the candidate at ``row["coefficient"]``) and returns the
    diagnosis of what it leaves (steps 3-7, the candidate's bounds shifted by its coefficient), or None where that
    model cannot be simulated. Where the fitted model leaves no significant residual (verdict "none") or asks for more
    or less of the same candidate, the candidate is named; otherwise the verdict stays, with what the fitted model
    leaves. The report returned says so under "fitted_model_check" (the effect, its coefficient, the base re-tune,
    both verdicts); an empty dict where nothing was simulated."""
    verdict = report["verdict"]
    name = verdict.get("partial_candidate")
    if verdict["kind"] != "unexplained" or name is None:
        return {**report, "fitted_model_check": {}}
    row = next(r for r in report["candidates"] if r["effect"] == name)
    after = on_fitted_model(row)
    if after is None:
        return {**report, "fitted_model_check": {}}
    left = after["verdict"]
    check = {"effect": name, "coefficient": float(row["coefficient"]), "base_retune": row["base_retune_with"],
             "verdict_before": verdict["text"], "verdict_on_fitted_model": left["text"]}
    verdict = verdict_on_fitted_model(verdict, row, left, after["candidates"])
    return {**report, "verdict": verdict, "fitted_model_check": check}


# --- the driver: simulations with common random numbers -----------------------------------------

DEFAULT_BASE_PARAMETERS = ("material.bond_stiffness_scale", "material.bond_strength_scale", "material.kn_n_per_m")
"""What a user re-tunes before blaming a missing effect: bond stiffness, bond strength, ball stiffness."""
DEFAULT_BASE_STEP = 0.25
"""Relative finite-difference step [1] of the base-parameter sensitivities."""


def signature_seeds_of(scene, count: int, signatures: int | None = None) -> list[int]:
    """The structure seeds [1] of the base sensitivities and candidate signatures (step 2): the ``signatures``
    (default ``count``) seeds after the model's ``count`` (:func:`~aerowarp.fit.compare.model_seeds_of`), so that
    their noise is independent of the residual's."""
    from .compare import model_seeds_of
    first = model_seeds_of(scene, count)[-1] + 1
    return [first + j for j in range(max(int(count if signatures is None else signatures), 1))]


def extension_seeds_of(scene, count: int, extra: int, signatures: int | None = None) -> list[int]:
    """The ``extra`` structure seeds [1] on which step 2 re-measures a noisy signature: after the model's ``count``
    seeds and the ``signatures`` signature seeds (:func:`signature_seeds_of`), so disjoint from both."""
    from ..errors import InputError
    if int(extra) < 0:
        raise InputError("--extra-signature-seeds", None, f"must be 0 or more, got {extra}",
                         "give 0 to measure every signature on the K signature seeds only")
    first = signature_seeds_of(scene, count, signatures)[-1] + 1
    return [first + j for j in range(int(extra))]


def check_seeds(model_seeds: int, signature_seeds: int) -> None:
    """Refuse a seed count [1] below 1, naming its option."""
    from ..errors import InputError
    for option, count in (("--model-seeds", model_seeds), ("--signature-seeds", signature_seeds)):
        if int(count) < 1:
            raise InputError(option, None, f"must be at least 1, got {count}", "give a positive number, such as 4")


def check_levels(alpha: float, guard_alpha: float) -> None:
    """Refuse a significance level [1] outside (0, 1), naming its option."""
    from ..errors import InputError
    for option, level in (("--alpha", alpha), ("--guard-alpha", guard_alpha)):
        if not 0.0 < level < 1.0:
            raise InputError(option, None, f"must lie between 0 and 1, got {level}", "give a level such as 0.025 or 0.01")


def base_variants(scene, base_parameters: Sequence[str] = DEFAULT_BASE_PARAMETERS,
                  base_step: float = DEFAULT_BASE_STEP) -> dict[str, dict]:
    """{base parameter: the override that steps it by ``base_step`` [1] relative}: the base sensitivities' scenes."""
    return {p: {p: _get_path(scene, p) * (1.0 + base_step)} for p in base_parameters}


def _get_path(scene, dotted: str):
    section, _, key = dotted.partition(".")
    value = getattr(scene.get(section), key, None) if scene.get(section) is not None else None
    if value is None or isinstance(value, bool) or not isinstance(value, (int, float)):
        from ..errors import InputError
        raise InputError(scene.source, dotted, "is not a numeric scene parameter", "name a base parameter like material.kn_n_per_m")
    return float(value)


def active_effects(scene) -> dict:
    """{name: strength} of the scene's effects that are off null."""
    from ..effects.apply import scene_effects
    from ..effects.base import get_effect
    out = {}
    for name, params in scene_effects(scene).items():
        effect = get_effect(name)
        if not effect.is_null(params):
            out[name] = getattr(params, effect.strength)
    return out


def candidate_overrides(scene, effect, coefficient: float = 1.0) -> dict:
    """Overrides switching ``effect`` on at null + coefficient * (probe - null)."""
    value = effect.null + coefficient * (effect.probe - effect.null)
    return {f"effects.{effect.name}.{effect.strength}": float(value)}


def coefficient_bounds(effect) -> tuple[float, float]:
    """Bounds of the diagnosis coefficient c (strength = null + c (probe - null)) from the strength's bounds."""
    lo, hi = effect.strength_bounds
    span = effect.probe - effect.null
    a, b = (lo - effect.null) / span, (hi - effect.null) / span
    return (min(a, b), max(a, b))


DEFAULT_MODEL_SEEDS = 4
"""Structure realisations of the model [1]: their scatter is measured, not assumed (>= 2 to estimate it)."""


def noise_terms(blocks: Sequence[Block], model_per_seed: Sequence[list[np.ndarray]] | None) -> list[VarianceTerm]:
    """The independent noise sources of (measured mean - model mean), as stacked raw-unit rows:

    - per test with replicate curves: the replicates' deviations of all its quantities together (covariance of
      their mean, n - 1 dof): the stress, lateral strain and broken bonds of one replicate are one specimen's, so
      their scatter is correlated; separate terms per quantity would miss that covariance and understate the
      variance of any statistic that weighs two quantities of one test alike;
    - per block without: its stated noise or a feature's standard deviation (``data_sigma``, ``data_dof``);
    - the model: its K structure seeds' deviations from their mean (K - 1 dof), or, with one seed, one
      more specimen like the data's.
    """
    sizes = [b.n for b in blocks]
    offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
    total = int(offsets[-1])

    def placed(rows_of: dict[int, np.ndarray]) -> np.ndarray:
        """The rows of some blocks (``{block index: (m, n_block)}``, the same m) in the stacked layout."""
        m = next(iter(rows_of.values())).shape[0]
        full = np.zeros((m, total))
        for k, rows in rows_of.items():
            full[:, offsets[k]:offsets[k + 1]] = rows
        return full

    replicated: dict[tuple[str, int], dict[int, np.ndarray]] = {}
    terms, specimen_terms = [], []
    for k, block in enumerate(blocks):
        if block.replicate_deviations is not None and np.shape(block.replicate_deviations)[0] >= 2:
            dev = np.asarray(block.replicate_deviations, float)
            replicated.setdefault((block.test_id, dev.shape[0]), {})[k] = dev
        elif block.data_sigma is not None:
            cov = dataclasses.replace(block, sigma=np.asarray(block.data_sigma, float)).covariance()
            rows = np.linalg.cholesky(cov + 1e-12 * np.mean(np.diag(cov)) * np.eye(block.n)).T
            source, full = f"{block.test_id}.{block.quantity}: {block.noise_source}", placed({k: rows})
            terms.append(VarianceTerm(full, float(block.data_dof), source))
            specimen_terms.append(VarianceTerm(full, float(block.data_dof), f"model seed taken as one specimen like {source}",
                                               of_model=True))
    for (test_id, n), deviations in replicated.items():
        source = f"{test_id} ({', '.join(blocks[k].quantity for k in deviations)}): {n} replicates"
        terms.append(VarianceTerm(placed({k: d / math.sqrt(n * (n - 1)) for k, d in deviations.items()}), float(n - 1), source))
        specimen_terms.append(VarianceTerm(placed({k: d / math.sqrt(n - 1) for k, d in deviations.items()}), float(n - 1),
                                           f"model seed taken as one specimen like {source}", of_model=True))
    if model_per_seed is not None and len(model_per_seed) >= 2:
        stacked = np.vstack([stack_blocks(p) for p in model_per_seed])
        terms.append(mean_deviation_term(stacked - stacked.mean(axis=0), f"model: {len(model_per_seed)} structure seeds", of_model=True))
    else:
        terms += specimen_terms
    return terms


def diagnose(scene, targets, candidates: Sequence[str] | None = None, base_parameters: Sequence[str] = DEFAULT_BASE_PARAMETERS,
             executor=None, alpha: float = DEFAULT_ALPHA, guard_alpha: float = DEFAULT_GUARD_ALPHA,
             ambiguity_chi2: float = DEFAULT_AMBIGUITY_CHI2, base_step: float = DEFAULT_BASE_STEP, model_seeds: int = DEFAULT_MODEL_SEEDS,
             signature_seeds: int | None = None, extra_signature_seeds: int | None = None) -> dict:
    """Simulate the base model, its base-parameter sensitivities and every candidate's signature (each on the same
    structure seeds with and without its change: common random numbers), then :func:`linear_diagnosis` with the
    noise measured from the replicates and the model's seeds. The base model of the residual runs on the scene's
    ``model_seeds`` seeds (:func:`~aerowarp.fit.compare.model_seeds_of`, as ``compare``), the sensitivities and
    signatures on the next ``signature_seeds`` (default ``model_seeds``; module docstring, step 2); a candidate whose
    signature reliability is below :data:`RELIABILITY_TARGET` is measured on as many more as should take it there, at
    most ``extra_signature_seeds`` (default ``SIGNATURE_SEED_FACTOR - 1`` times ``signature_seeds``; 0: none),
    :func:`extension_counts` and :func:`extension_seeds_of`. The model's seeds set the residual's share of model
    noise, the signatures' the candidates' directions. Returns the JSON-ready report."""
    from ..effects.base import get_effect, list_effects
    from .compare import comparable, model_seeds_of, predictions, run_scenes, scenes_for_targets
    from .targets import designs_present, simulated_targets, skipped_tests

    sims = simulated_targets(list(targets))
    present = active_effects(scene)
    names = [e.name for e in list_effects()] if candidates is None else list(candidates)
    effects = [get_effect(n, "--candidates") for n in names if n not in present]
    base_values = {p: _get_path(scene, p) for p in base_parameters}
    seeds = model_seeds_of(scene, model_seeds)
    signature_count = model_seeds if signature_seeds is None else int(signature_seeds)
    check_levels(alpha, guard_alpha)
    check_seeds(model_seeds, signature_count)
    signature_seed_list = signature_seeds_of(scene, model_seeds, signature_count)
    most = (SIGNATURE_SEED_FACTOR - 1) * signature_count if extra_signature_seeds is None else extra_signature_seeds
    more = extension_seeds_of(scene, model_seeds, most, signature_count)

    base_scenes = scenes_for_targets(scene, sims)
    records: dict[tuple[str, int, int], dict] = {}

    def simulate(plan, desc: str) -> None:
        """Run every (label, changes, seeds, effect or None) of ``plan`` on every test the effect acts at, filing
        the records under (label, test index, seed)."""
        todo, keys, labels = [], [], []
        for label, changes, seed_list, effect in plan:
            for seed in seed_list:
                for k, target in enumerate(sims):
                    if effect is not None and not effect.acts_at(base_scenes[k].get("protocol"), effect.with_strength(effect.probe)):
                        continue
                    keys.append((label, k, seed))
                    todo.append(scenes_for_targets(scene, [target], dict(changes) | {"structure.seed": seed})[0])
                    labels.append(f"{label} @ {target.test_id} seed {seed}")
        records.update(zip(keys, run_scenes(todo, executor, desc=desc, labels=labels)))

    signature_variants = [(f"base:{p}", changes, None) for p, changes in base_variants(scene, base_parameters, base_step).items()]
    signature_variants += [(f"effect:{e.name}", candidate_overrides(scene, e), e) for e in effects]
    simulate([("base", {}, seeds, None), ("base", {}, signature_seed_list, None)]
             + [(label, changes, signature_seed_list, effect) for label, changes, effect in signature_variants], "diagnose")

    def preds(label, seed):
        return predictions(sims, [records.get((label, k, seed), records[("base", k, seed)]) for k in range(len(sims))])

    def mean_preds(label, seed_list):
        per_seed = [preds(label, seed) for seed in seed_list]
        return [np.mean([p[b] for p in per_seed], axis=0) for b in range(len(per_seed[0]))], per_seed

    base_pred, base_per_seed = mean_preds("base", seeds)
    all_blocks = [b for t in sims for b in t.blocks]
    blocks, kept, missing = comparable(all_blocks, base_pred)
    keep = [bool(np.all(np.isfinite(p))) for p in base_pred]

    def kept_only(values):
        return [v for v, k in zip(values, keep) if k]

    # raw units: the error tables; log units (log_block): the statistics, per seed then averaged (common random numbers)
    stats_blocks = [log_block(b) for b in blocks]
    floors = [log_floor(b) for b in blocks]
    def logs(per_seed):
        return [[log_transform(v, f) for v, f in zip(kept_only(p), floors)] for p in per_seed]

    base_log = logs(base_per_seed)

    def change(label, seed_list, per_unit: float = 1.0):
        """(raw change of the seed-mean model, mean over seeds of the change of g, each seed's deviation from that
        mean) of ``label`` against the base on ``seed_list``, per unit."""
        b_mean, b_seeds = mean_preds("base", seed_list)
        q_mean, q_seeds = mean_preds(label, seed_list)
        raw_change = [np.nan_to_num((q - b0) / per_unit) for q, b0 in zip(kept_only(q_mean), kept_only(b_mean))]
        per_seed = [[np.nan_to_num((q[j] - b[j]) / per_unit) for j in range(len(kept))] for q, b in zip(logs(q_seeds), logs(b_seeds))]
        log_change = [np.mean([seed[j] for seed in per_seed], axis=0) for j in range(len(kept))]
        deviations = [[seed[j] - log_change[j] for j in range(len(kept))] for seed in per_seed]
        return raw_change, log_change, deviations

    def residuals_against(model_raw, model_logs) -> tuple[list[np.ndarray], list[np.ndarray], list[VarianceTerm]]:
        """The data minus a model run on ``seeds``: (in raw units, against its seed-mean ``model_raw``; in the
        statistics' units, against the mean over seeds of its ``model_logs``; the noise terms with its seeds' scatter)."""
        return ([b.measured - p for b, p in zip(blocks, model_raw)],
                [b.measured - np.mean([p[j] for p in model_logs], axis=0) for j, b in enumerate(stats_blocks)],
                noise_terms(stats_blocks, model_logs if len(seeds) >= 2 else None))

    residual, residual_log, terms = residuals_against(kept, base_log)
    base_columns, base_columns_log = {}, {}
    for p in base_parameters:
        base_columns[p], base_columns_log[p], _ = change(f"base:{p}", signature_seed_list, base_values[p] * base_step)
    signatures, seeds_of = {}, {e.name: list(signature_seed_list) for e in effects}

    def candidate(effect, label: str, per_unit: float = 1.0) -> Candidate:
        """The candidate ``effect`` with its signature ``label`` (per unit coefficient) on its own seeds."""
        signatures[effect.name], signature_log, deviations = change(label, seeds_of[effect.name], per_unit)
        return Candidate(effect.name, signature_log, coefficient_bounds(effect), tuple(effect.shows_in), effect.meaning,
                         deviations, effect.touches_structure)

    cands = [candidate(e, f"effect:{e.name}") for e in effects]

    def linear(candidates: Sequence[Candidate], residual_raw=residual, residual_stats=residual_log, model_terms=terms) -> dict:
        return linear_diagnosis(stats_blocks, residual_stats, base_columns_log, candidates, alpha=alpha, guard_alpha=guard_alpha,
                                ambiguity_chi2=ambiguity_chi2, designs_present=designs_present(list(targets)),
                                variance_terms=model_terms, raw=RawView(blocks, residual_raw, base_columns, signatures))

    by_name = {e.name: e for e in effects}

    def on_seeds_too(counts: dict[str, int], further: list[int], desc: str) -> dict[str, Candidate]:
        """{name: the candidate measured on its seeds and the first ``counts[name]`` of the ``further`` ones} (base
        and effect runs there)."""
        simulate([("base", {}, further[:max(counts.values())], None)]
                 + [(f"effect:{n}", candidate_overrides(scene, by_name[n]), further[:count], by_name[n]) for n, count in counts.items()],
                 desc)
        for name, count in counts.items():
            seeds_of[name] += further[:count]
        return {name: candidate(by_name[name], f"effect:{name}") for name in counts}

    report = linear(cands)
    noisy = extension_counts(report["candidates"], len(more))
    if noisy:   # step 2: a noisy signature is measured on more seeds before any verdict
        again = on_seeds_too(noisy, more, "diagnose: more signature seeds")
        cands = [again.get(c.name, c) for c in cands]
        report = linear(cands)

    def remeasure(name: str, coefficient: float) -> Candidate:
        label = f"effect:{name}@{coefficient:.6g}"
        effect = by_name[name]
        simulate([(label, candidate_overrides(scene, effect, coefficient), seeds_of[name], effect)], "diagnose: refine")
        return candidate(effect, label, coefficient)

    def on_more_seeds(name: str, count: int) -> Candidate:   # step 9: the extension seeds after step 2's
        further = extension_seeds_of(scene, model_seeds, len(more) + count, signature_count)[len(more):]
        return on_seeds_too({name: count}, further, "diagnose: a noisy leftover's seeds")[name]

    def refine(first: dict, candidates: Sequence[Candidate]) -> dict:
        return refine_best_candidate(first, candidates, linear, remeasure)

    def on_fitted_model(row: dict) -> dict | None:   # step 10: the fitted model on the model's seeds
        effect, a = by_name[row["effect"]], float(row["coefficient"])
        base = {p: base_values[p] + row["base_retune_with"][p] for p in base_parameters}
        if any(value <= 0.0 for value in base.values()):
            return None
        label = f"fitted:{effect.name}@{a:.6g}"
        simulate([(label, base | candidate_overrides(scene, effect, a), seeds, None)], "diagnose: the fitted model")
        fitted_mean, fitted_per_seed = mean_preds(label, seeds)
        fitted_log = logs(fitted_per_seed)
        fitted_raw = kept_only(fitted_mean)
        if not all(np.all(np.isfinite(p)) for p in fitted_raw):
            return None
        more_or_less = [beyond(c, a) if c.name == effect.name else c for c in cands]
        return linear(more_or_less, *residuals_against(fitted_raw, fitted_log))

    report = measure_leftover_again(refine(report, cands), cands, linear, refine, on_more_seeds if more else None)
    report = check_on_fitted_model(report, on_fitted_model)
    for row in report["candidates"]:
        e = by_name[row["effect"]]
        row["expected_strength"] = e.null + row["coefficient"] * (e.probe - e.null)
        row["strength_parameter"] = e.strength
        row["unit"] = e.unit
        row["declared_regimes"] = list(e.regimes)
        row["conditions"] = e.conditions
    inertial = [record["summary"].get("inertial_number_elastic", math.nan) for key, record in records.items() if key[0] == "base"]
    report["model_inertial_number"] = float(np.nanmedian(inertial)) if np.isfinite(inertial).any() else math.nan
    report["verdict"]["text"] += loading_note(report["verdict"], report["model_inertial_number"])
    report["scene"] = scene.source
    report["model_seeds"] = seeds
    report["signature_seeds"] = signature_seed_list
    report["signature_seeds_added"] = {"effects": noisy, "seeds": more[:max(noisy.values(), default=0)]}
    report["already_in_scene"] = present
    report["tests"] = [{"id": t.test_id, "replicates": t.replicate_ids, "kind": t.kind, "conditions": t.conditions,
                        "regimes": t.regimes.summary() if t.regimes else {}} for t in sims]
    report["not_compared"] = {"missing_in_simulation": missing, "skipped": skipped_tests(list(targets))}
    report["simulations"] = len(records)
    report["noise"] = sorted({f"{b.test_id}.{b.quantity}: {b.noise_source}" for b in blocks})
    report["statistics_units"] = (f"log: g(v) = asinh(v / (2 s0)), s0 = {LOG_FLOOR_FRACTION:g} of each block's scale "
                                  "(t, t^2 drop and segments on relative errors; error tables in the quantities' units)")
    return report


def format_report(report: dict) -> str:
    """The readable table printed by ``aerowarp diagnose``."""
    lines = [f"Diagnosis of {report.get('scene', 'the model')} ({report['points']} compared points, "
             f"{report.get('simulations', '?')} simulations)", "", "Where the model fails (relative RMS error; chi2 per point):"]
    now, retuned = report["errors"], report["errors_after_base_retune"]
    added = report.get("signature_seeds_added", {})
    rows = [(f"{title} {name}", now[key][name], retuned[key][name]) for title, key in ERROR_TABLES[:3] for name in sorted(now[key])]
    width = max([30] + [len(where) + 2 for where, _, _ in rows])
    lines.append(f"  {'':<{width}}{'now':>9}{'chi2/pt':>9}{'after base re-tune':>20}")
    lines += [f"  {where:<{width}}{e['relative_rms']:>9.3f}{e['chi2_per_point']:>9.2f}{r['relative_rms']:>20.3f}" for where, e, r in rows]
    worst = (report.get("residual_segments_after_base_retune") or [None])[0]
    lines += ["", f"Misfit after re-tuning {', '.join(report['base_parameters']) or 'nothing'}: working chi2 = {report['chi2_after_base_retune']:.1f} "
              f"on {report['dof_after_base_retune']} points; most significant residual segment: "
              + (f"{worst['test']} {worst['regime']} {worst['shape']} (t = {worst['t']:.1f}, {worst['dof']:.1f} dof, "
                 f"p corrected = {worst['p_corrected']:.2g})" if worst else "none"),
              "Noise: " + "; ".join(t["source"] if isinstance(t, dict) else str(t) for t in report.get("noise_terms", [])),
              f"Statistics: {report.get('statistics_units', 'the quantities themselves')}",
              f"Seeds: model {report.get('model_seeds', '?')}, signatures and base sensitivities {report.get('signature_seeds', '?')}"
              + (f"; the noisy signatures (R < {RELIABILITY_TARGET:g}) also on the first of {added['seeds']}: "
                 + ", ".join(f"{name} {count}" for name, count in added["effects"].items()) if added.get("effects") else ""),
              "",
              "Candidates, ranked by the chi2 each is expected to remove:",
              f"  {'effect':<26}{'t^2 drop':>10}{'p (corr.)':>11}{'signif.':>8}{'R':>8}{'t_align':>9}{'strength':>11}{'error now->after':>18}  fixes"]
    for row in report["candidates"]:
        lines.append(f"  {row['effect']:<26}{row['chi2_drop']:>10.1f}{row['p_value_corrected']:>11.2g}"
                     f"{'yes' if row['significant'] else ('no' if row['resolvable'] else 'unres.'):>8}"
                     f"{row['signature_reliability']:>8.3g}{row['signature_alignment_t']:>9.3g}"
                     f"{row.get('expected_strength', row['coefficient']):>11.3g}{row['expected_error_before']:>9.3f}->{row['expected_error_after']:<8.3f} "
                     f"{', '.join(row['fixes_regimes'] + row['fixes_features'] + row['fixes_tests']) or '-'}")
    lines.append(f"  R: |signature|^2 over its own seed noise (~1: seed noise only); t_align: the residual's projection on the "
                 "signature over what the signature's seed noise gives (Student t); unres.: R < "
                 f"{MIN_SIGNATURE_RELIABILITY:g} and t_align not significant, this data cannot resolve the effect")
    groups = [g for g in report["ambiguity_groups"] if len(g["effects"]) > 1]
    for group in groups:
        lines.append(f"  ambiguity group: {', '.join(group['effects'])}")
        for sep in group["separations"]:
            lines.append(f"    to tell {sep['effects'][0]} from {sep['effects'][1]}: {sep['separating_tests'][0]}")
    if groups:
        lines.append(f"    (declared by the effects; to simulate which test would separate them: "
                     f"aerowarp plan-test {report.get('scene', 'SCENE')} --diagnosis diagnosis.json --out plan)")
    if report.get("already_in_scene"):
        lines.append(f"  already in the scene (not candidates): {', '.join(report['already_in_scene'])}")
    for step in report.get("refinements", []):
        lines.append(f"  re-checked: {step['effect']} re-measured at {step['to_probe_strengths']:.3g} probe strengths "
                     f"(from {step['from_probe_strengths']:.3g}); the verdict before: {step['verdict_before']}")
    again = report.get("leftover_measured_again") or {}
    if again:
        lines.append(f"  re-checked: {again['effect']} measured on {again['signature_seeds']} seeds; the verdict before: "
                     f"{again['verdict_before']}")
    fitted = report.get("fitted_model_check") or {}
    if fitted:
        lines.append(f"  re-checked: the model fitted with {fitted['effect']} at {fitted['coefficient']:.3g} probe strengths, "
                     f"simulated; the verdict before: {fitted['verdict_before']}")
    lines += ["", f"Verdict: {report['verdict']['text']}"]
    return "\n".join(lines)
