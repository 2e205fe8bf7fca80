"""Measured targets: a dataset's tests turned into residual blocks with their regimes and noise.

Replicates: tests of the same kind and conditions whose ``same_as`` names the same lead test (or the
lead itself) and that all give curves form one target; their pointwise spread is the noise of the
mean, and the lag-1 autocorrelation of their deviations gives the correlation length along the curve.
Without replicates the noise is stated: ``noise_rel`` of the curve's scale (or of a feature's mean),
correlated over ``noise_corr_strain``.

Each block also keeps what the diagnosis needs to estimate the noise instead of assuming it: the
replicates' deviations from their mean (curves), or the measured value's standard deviation and its
degrees of freedom (features, stated noise). The block's ``sigma`` (``sigma_rep^2 / n +
model_noise_factor * sigma_rep^2``: the model's structure realisation scatters like one more specimen)
is the working metric of whitening and of the errors per point.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..errors import InputError
from ..lab.compression import THESIS_LINEAR_BOUND
from ..lab.dataset import OBSERVABLE_COLUMNS
from .regimes import Regimes, detect_regimes
from .residuals import Block, correlation_length_from_deviations, path_coordinate, shift_fraction_from_deviations, smooth_positive

SIMULATED_KINDS = ("compression", "cyclic_compression", "flexure")
CURVE_FEATURES = ("modulus_pa", "strength_pa", "failure_strain", "flexural_modulus_pa", "flexural_strength_pa")
"""Features computed from a simulated stress-strain curve (aerowarp.lab.compression); a flexure run's
curve is its bottom-fibre stress against its bending strain."""
OBSERVABLE_FEATURES = {
    "bet_surface_area_m2_per_kg": "specific_surface_area_m2_per_kg",
    "broken_bond_fraction": "broken_bond_fraction",
    "poisson_ratio": "poisson_ratio",
}
"""Measured feature -> the simulated curve column (at ``applied_strain``) or summary key it is compared with."""
ELASTIC_FEATURES = ("poisson_ratio",)
"""Features the simulation reads from the initial linear part (like the modulus): the run goes past it."""
RESOLUTION = {"lateral_strain": 1e-4, "broken_bond_fraction": 1e-3, "shear_broken_bond_fraction": 1e-3}
"""Smallest meaningful value [1] of an observable curve: the floor of its scale and of its replicate spread,
so that a curve that stays at zero (no acoustic events in any replicate) still has a finite noise."""


@dataclasses.dataclass(frozen=True)
class NoiseModel:
    """Stated noise where replicates give none: ``noise_rel`` [1] of a block's scale, correlation length
    ``noise_corr_strain`` [1]; ``model_noise_factor`` [1]: the model's seed scatter in units of one specimen's."""

    noise_rel: float = 0.05
    noise_corr_strain: float = 0.05
    model_noise_factor: float = 1.0
    max_points: int = 120


@dataclasses.dataclass
class Target:
    """One simulated condition and what is compared there."""

    test_id: str
    replicate_ids: list[str]
    kind: str
    conditions: dict
    max_strain: float
    turning_strains: tuple[float, ...]
    blocks: list[Block]
    curve: tuple[np.ndarray, np.ndarray] | None
    replicate_curves: list[tuple[np.ndarray, np.ndarray]]
    regimes: Regimes | None
    skipped: dict
    modulus_max_strain: float | None
    span_to_thickness: float | None = None       # flexure: the specimen's support span over its thickness [1]


def _turning_strains(strain: np.ndarray) -> tuple[float, ...]:
    """Strains [1] at the reversals of a cyclic curve, then its last strain."""
    from ..lab.cyclic import turning_points
    idx = turning_points(strain)
    return tuple(float(strain[i]) for i in idx[1:])


def _resample(strain: np.ndarray, stress: np.ndarray, max_points: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(x, strain, stress) at up to ``max_points`` points evenly spaced in the path coordinate x."""
    x = path_coordinate(strain)
    if strain.size <= max_points:
        return x, strain, stress
    grid = np.linspace(x[0], x[-1], max_points)
    return grid, np.interp(grid, x, strain), np.interp(grid, x, stress)


def _curve_block(target_id, quantity: str, curves, noise: NoiseModel, labels=None) -> tuple[Block, Regimes | None, tuple]:
    """One curve block (``quantity`` along the path coordinate of the lead curve) from one or more replicate
    (strain, values) records: their mean, and the noise from their spread or the stated ``noise``. The regimes
    are detected from this curve unless ``labels`` (the stress curve's, on the same rows) are given."""
    lead_strain, lead_values = curves[0]
    x, strain, values_lead = _resample(lead_strain, lead_values, noise.max_points)
    floor = RESOLUTION.get(quantity, 0.0)
    if len(curves) > 1:
        stack = np.vstack([np.interp(x, path_coordinate(e), v) for e, v in curves])
        mean = stack.mean(axis=0)
        std = stack.std(axis=0, ddof=1)
        scale = max(float(np.max(np.abs(mean))), 10.0 * floor)
        std = smooth_positive(std, max(1e-3 * scale, floor))
        n = len(curves)
        sigma = std * math.sqrt(1.0 / n + noise.model_noise_factor)
        normalised = (stack - mean) / std
        shift = shift_fraction_from_deviations(normalised)
        corr = correlation_length_from_deviations(x, normalised - normalised.mean(axis=1, keepdims=True))
        source = f"{n} replicates (level-shift share {shift:.2f}, correlation length {corr:.3g})"
        deviations, data_sigma = stack - mean, None
    else:
        mean = values_lead
        scale = max(float(np.max(np.abs(mean))), 10.0 * floor)
        sigma = noise.noise_rel * np.maximum(np.abs(mean), 0.05 * scale) * math.sqrt(1.0 + noise.model_noise_factor)
        corr = noise.noise_corr_strain
        shift = 0.0
        source = f"stated: {noise.noise_rel:g} of the {quantity}, correlated over {noise.noise_corr_strain:g} strain"
        deviations, data_sigma = None, sigma / math.sqrt(1.0 + noise.model_noise_factor)
    regimes = detect_regimes(strain, mean) if labels is None else None
    block = Block(target_id, quantity, "curve", x, strain, mean, sigma, float(corr),
                  regimes.labels if regimes is not None else labels, scale, source, shift,
                  replicate_deviations=deviations, data_sigma=data_sigma)
    return block, regimes, (strain, mean)


def _feature_block(target_id, name, feature, noise: NoiseModel, label: str, strain: float) -> Block:
    mean = float(feature.mean)
    n = feature.n or (len(feature.values) if feature.values else 1)
    if feature.std is not None and feature.std > 0:
        sigma = feature.std * math.sqrt(1.0 / n + noise.model_noise_factor)
        source = f"replicate spread ({n} specimens)"
        data_sigma, dof = feature.std / math.sqrt(n), (float(n - 1) if n > 1 else math.inf)
    else:
        sigma = noise.noise_rel * abs(mean) * math.sqrt(1.0 / n + noise.model_noise_factor) if mean else noise.noise_rel
        source = f"stated: {noise.noise_rel:g} of the value"
        data_sigma, dof = (noise.noise_rel * abs(mean) if mean else noise.noise_rel) / math.sqrt(n), math.inf
    return Block(target_id, name, "feature", np.zeros(1), np.array([strain]), np.array([mean]), np.array([sigma]), 0.0,
                 np.array([label]), abs(mean) if mean else 1.0, source, data_sigma=np.array([data_sigma]), data_dof=dof)


def _groups(dataset, only: list[str] | None) -> list[list]:
    tests = [t for t in dataset.tests if only is None or t.id in only or (t.same_as in (only or []))]
    lead_of = {}
    groups: dict[str, list] = {}
    for t in tests:
        lead = t.same_as if t.same_as is not None else t.id
        lead_test = next((u for u in dataset.tests if u.id == lead), t)
        same = (t.kind == lead_test.kind and t.conditions.get("strain_rate_per_s") == lead_test.conditions.get("strain_rate_per_s")
                and t.conditions.get("temperature_c") == lead_test.conditions.get("temperature_c") and t.curve is not None
                and lead_test.curve is not None)
        key = lead if same else t.id
        lead_of[t.id] = key
        groups.setdefault(key, []).append(t)
    return list(groups.values())


def build_targets(dataset, noise: NoiseModel = NoiseModel(), tests: list[str] | None = None) -> list[Target]:
    """The comparable targets of ``dataset``: simulatable kinds of the dataset's own material with a curve or
    comparable features. Tests left out are listed with the reason in each target's ``skipped`` (and in
    :func:`skipped_tests`)."""
    targets = []
    if tests is not None:
        unknown = sorted(set(tests) - {t.id for t in dataset.tests})
        if unknown:
            raise InputError("--tests", unknown[0], "is not a test of the dataset", f"use ids from {dataset.path}")
    for group in _groups(dataset, tests):
        lead = group[0]
        why = _not_simulatable(dataset, lead, explicit=tests is not None)
        if why:
            targets.append(Target(lead.id, [t.id for t in group], lead.kind, dict(lead.conditions), 0.0, (), [], None, [],
                                  None, {lead.id: why}, None))
            continue
        blocks, regimes, curve, skipped = [], None, None, {}
        with_curves = [t for t in group if t.curve is not None]
        curves = [t.curve for t in with_curves]
        max_strain = 0.0
        turning: tuple = ()
        if curves:
            block, regimes, curve = _curve_block(lead.id, "stress_pa", [(np.asarray(e, float), np.asarray(s, float))
                                                                        for e, s in curves], noise)
            blocks.append(block)
            for name in OBSERVABLE_COLUMNS:
                if all(name in t.observables for t in with_curves):
                    blocks.append(_curve_block(lead.id, name, [(np.asarray(t.curve[0], float), np.asarray(t.observables[name], float))
                                                               for t in with_curves], noise, labels=block.labels)[0])
            max_strain = float(np.max(curve[0]))
            if lead.kind == "cyclic_compression":
                turning = _turning_strains(np.asarray(curves[0][0], float))
        bound = lead.modulus_max_strain
        modulus_bound = THESIS_LINEAR_BOUND if bound == "default" else bound
        applied = float(lead.features["applied_strain"].mean) if "applied_strain" in lead.features else None
        for name, feature in lead.features.items():
            if name in CURVE_FEATURES:
                label = f"feature:{name}"
                blocks.append(_feature_block(lead.id, name, feature, noise, label, 0.0))
                to_failure = 1.02 * float(lead.features["failure_strain"].mean) if "failure_strain" in lead.features else 0.0
                needed = {"modulus_pa": 2.0 * (modulus_bound or THESIS_LINEAR_BOUND),
                          "flexural_modulus_pa": 2.0 * (modulus_bound or THESIS_LINEAR_BOUND),
                          "strength_pa": to_failure, "flexural_strength_pa": to_failure,
                          "failure_strain": 1.02 * float(feature.mean)}[name]
                max_strain = max(max_strain, needed)
            elif name in OBSERVABLE_FEATURES:
                blocks.append(_feature_block(lead.id, name, feature, noise, f"feature:{name}", applied or 0.0))
                elastic = 2.0 * (modulus_bound or THESIS_LINEAR_BOUND) if name in ELASTIC_FEATURES else 0.0
                max_strain = max(max_strain, applied or 0.0, elastic)
            elif name not in ("applied_strain", "density_kg_m3"):
                skipped[f"{lead.id}.{name}"] = "no simulated counterpart"
        if not blocks:
            targets.append(Target(lead.id, [t.id for t in group], lead.kind, dict(lead.conditions), 0.0, (), [], None, [],
                                  None, {lead.id: "nothing comparable (no curve, no modulus/strength/failure strain)"}, None))
            continue
        aspect = None
        if lead.kind == "flexure" and {"span_m", "thickness_m"} <= set(lead.specimen):
            aspect = float(f'{lead.specimen["span_m"] / lead.specimen["thickness_m"]:.2g}')   # beams of one design share runs
        targets.append(Target(lead.id, [t.id for t in group], lead.kind, dict(lead.conditions), max_strain, turning, blocks,
                              curve, curves, regimes, skipped, modulus_bound, aspect))
    return targets


def _not_simulatable(dataset, test, explicit: bool) -> str | None:
    if test.kind not in SIMULATED_KINDS:
        return f"kind {test.kind!r} is not simulated by compare (only {', '.join(SIMULATED_KINDS)})"
    if not explicit and dataset.material and test.material and test.material != dataset.material:
        return f"material {test.material!r} differs from the dataset's ({dataset.material!r}); name it with --tests to compare anyway"
    return None


def simulated_targets(targets: list[Target]) -> list[Target]:
    return [t for t in targets if t.blocks]


def skipped_tests(targets: list[Target]) -> dict:
    out = {}
    for t in targets:
        out.update(t.skipped)
    return out


def designs_present(targets: list[Target]) -> list[str]:
    """The test designs (keys of aerowarp.effects.TEST_DESIGNS) the dataset covers."""
    from ..effects.library import LIQUID_NITROGEN_C
    present = set()
    rates = {t.conditions.get("strain_rate_per_s") for t in simulated_targets(targets)}
    if len(rates - {None}) > 1:
        present.add("rate_sweep")
    for t in simulated_targets(targets):
        temperature = t.conditions.get("temperature_c", 21.0)
        if temperature <= LIQUID_NITROGEN_C + 50:
            present.add("cryogenic")
        else:
            present.add("room_temperature")
        if t.regimes is not None and "unloading" in t.regimes.names():
            present.add("unloading")
        if t.max_strain > 0.6:
            present.add("densification")
        if t.kind == "flexure":
            present.add("flexure")
        if any(b.quantity == "bet_surface_area_m2_per_kg" for b in t.blocks):
            present.add("surface_area")
    return sorted(present)
