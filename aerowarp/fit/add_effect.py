"""Add an effect to a scene: fit its strength to the data (and re-tune base parameters where asked), re-run, report.

The strength s is fitted by minimising the whitened misfit chi^2(s) (:mod:`aerowarp.fit.residuals`)
over the effect's bounds: a coarse scan of multiples of the probe strength (0.25x .. 4x), then a
parabolic refinement around the best point (each evaluation simulates every test, on the model's
structure seed). With ``retune``, one Gauss-Newton step on the named base parameters follows (their
sensitivities by finite differences), kept only if it lowers chi^2. The error before and after is
reported per test and per regime, and the new scene is written as TOML. A fit that stops at the end of the
strength's range is flagged (:meth:`AddEffectOutcome.bound_lines`). Given the drop the diagnosis expected
(its candidate row's ``expected_error_before`` -> ``expected_error_after``), the report says how much of it the fit
achieved: an effect that removes far less than expected may stand in for a mechanism outside the library that acts
like it, and the next diagnosis of the new scene says what is left.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np

from ..errors import InputError
from .compare import Comparison, compare
from .diagnose import DEFAULT_BASE_STEP, _get_path
from .error_measures import ERROR_TABLES
from .residuals import Whitener

SCAN_MULTIPLES = (0.25, 0.5, 1.0, 2.0, 4.0)
SHORTFALL_FRACTION = 0.5
"""Fraction [1] of the diagnosis's expected error drop below which the report warns that the fit fell short."""


@dataclasses.dataclass
class AddEffectOutcome:
    """The fitted effect, the comparisons before and after, and the new scene's overrides."""

    effect: str
    strength_parameter: str
    strength: float
    base_changes: dict
    before: Comparison
    after: Comparison
    evaluations: list
    scene: object
    expected_error_drop: float | None = None
    """The fraction [1] of the error the diagnosis expected the effect to remove (None: not given)."""
    bound_reached: float | None = None
    """The bound of the strength's range [its unit] the fit stopped at, on the effect's side of null (None: inside)."""

    def summary(self) -> dict:
        """JSON-ready errors before/after by test, regime, feature and observable."""
        before, after = self.before.errors(), self.after.errors()
        return {"effect": self.effect, "strength_parameter": self.strength_parameter, "strength": self.strength,
                "base_changes": self.base_changes, "error_before": self.before.error(), "error_after": self.after.error(),
                "error_all_before": self.before.error(observables=True), "error_all_after": self.after.error(observables=True),
                "noise_level": self.after.noise_level(), "noise_level_all": self.after.noise_level(observables=True),
                "systematic_error_before": self.before.systematic_error(), "systematic_error_after": self.after.systematic_error(),
                **{f"by_{key[:-1]}": {k: {"before": before[key][k]["relative_rms"], "after": after[key].get(k, {}).get("relative_rms")}
                                      for k in before[key]} for _, key in ERROR_TABLES},   # by_test, by_regime, ...
                "expected_error_drop": self.expected_error_drop, "bound_reached": self.bound_reached,
                "evaluations": self.evaluations}

    def text(self) -> str:
        """The lines printed by ``aerowarp add-effect``."""
        s = self.summary()
        lines = [f"{self.effect}: {self.strength_parameter} = {self.strength:.4g}"
                 + (f"; re-tuned {', '.join(f'{k} = {v:.4g}' for k, v in self.base_changes.items())}" if self.base_changes else "")]
        lines += self.bound_lines()
        for title, key in ERROR_TABLES:
            for name, e in s[f"by_{key[:-1]}"].items():
                after = e["after"]
                lines.append(f"  {title} {name}: error fell from {e['before']:.3f} to {after:.3f}" if after is not None and after <= e["before"]
                             else f"  {title} {name}: error rose from {e['before']:.3f} to {after if after is not None else float('nan'):.3f}")
        verb = "fell" if s["error_after"] <= s["error_before"] else "rose"
        lines.append(f"error {verb} from {s['error_before']:.3f} to {s['error_after']:.3f} (mean relative RMS over tests; "
                     f"noise level {s['noise_level']:.3f}, the error the measured scatter alone gives on average)")
        lines.append(f"beyond the noise: {s['systematic_error_before']:.3f} before, {s['systematic_error_after']:.3f} after"
                     + (f" ({1.0 - s['systematic_error_after'] / s['systematic_error_before']:.0%} of it removed)"
                        if s["systematic_error_before"] > 0 else " (the model was within the noise)"))
        lines += self.shortfall_lines(s["error_before"], s["error_after"])
        if s["by_observable"]:
            verb = "fell" if s["error_all_after"] <= s["error_all_before"] else "rose"
            lines.append(f"error {verb} from {s['error_all_before']:.3f} to {s['error_all_after']:.3f} "
                         f"(mean relative RMS over tests and observables; noise level {s['noise_level_all']:.3f})")
        return "\n".join(lines)

    def bound_lines(self) -> list[str]:
        """A warning where the fit stopped at the end of the strength's range: the data ask for more of the effect than it
        can give, which is what a mechanism outside the library that acts like it looks like."""
        if self.bound_reached is None:
            return []
        return [f"  {self.strength_parameter} stopped at the bound of its range ({self.bound_reached:.4g}): the data ask for "
                f"more {self.effect} than it can give; a mechanism that acts like it, beyond it, may be what is missing: "
                "run 'aerowarp diagnose' on the new scene to see what it leaves"]

    def shortfall_lines(self, before: float, after: float) -> list[str]:
        """The achieved error drop against the diagnosis's expected one, and a warning where it falls far short."""
        expected = self.expected_error_drop
        if expected is None or not before > 0:
            return []
        achieved = 1.0 - after / before
        lines = [f"error change: {-expected:+.0%} expected by the diagnosis, {-achieved:+.0%} achieved"]
        if expected > 0 and achieved < SHORTFALL_FRACTION * expected:
            lines.append(f"  less than {SHORTFALL_FRACTION:.0%} of what was expected: the data may hold a mechanism that "
                         f"acts like {self.effect} without being it; run 'aerowarp diagnose' on the new scene to see what "
                         "it leaves")
        return lines


def expected_error_drop(row: dict) -> float | None:
    """The fraction [1] of the error a diagnosis candidate ``row`` expects to remove: 1 - expected after / before."""
    before, after = row.get("expected_error_before"), row.get("expected_error_after")
    return 1.0 - after / before if before and after is not None else None


def chi2(comparison: Comparison) -> float:
    """Whitened misfit |L^-1 (measured - simulated)|^2 of a comparison."""
    return float(np.sum(Whitener(comparison.blocks)(comparison.residuals) ** 2))


def _parabola_vertex(xs, ys) -> float | None:
    (x0, x1, x2), (y0, y1, y2) = xs, ys
    denom = (x0 - x1) * (x0 - x2) * (x1 - x2)
    if denom == 0:
        return None
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denom
    b = (x2 ** 2 * (y0 - y1) + x1 ** 2 * (y2 - y0) + x0 ** 2 * (y1 - y2)) / denom
    return None if a <= 0 else -b / (2 * a)


def add_effect(scene, effect_name: str, targets, executor=None, retune: Sequence[str] = (), start: float | None = None,
               model_seeds: int = 1, expected_error_drop: float | None = None) -> AddEffectOutcome:
    """Fit ``effect_name``'s strength (and re-tune ``retune`` base parameters) to ``targets``; see the module docstring.

    ``start``: a first guess of the strength (e.g. the diagnosis's expected strength), scanned first;
    ``model_seeds`` [1]: the model is the mean over this many structure seeds (as in the diagnosis);
    ``expected_error_drop`` [1]: the fraction of the error the diagnosis expected the effect to remove, reported against
    the achieved one (:meth:`AddEffectOutcome.shortfall_lines`).
    """
    from ..effects.base import get_effect
    effect = get_effect(effect_name, "add-effect")
    lo, hi = effect.strength_bounds
    key = f"effects.{effect.name}.{effect.strength}"
    before = compare(scene, targets, executor, model_seeds=model_seeds)
    evaluations = []
    cache: dict[float, tuple[float, Comparison]] = {}

    def evaluate(strength: float, extra: dict | None = None) -> tuple[float, Comparison]:
        strength = float(np.clip(strength, lo, hi))
        if extra is None and strength in cache:
            return cache[strength]
        changes = {key: strength} | dict(extra or {})
        result = compare(scene, targets, executor, overrides=changes, model_seeds=model_seeds)
        value = chi2(result)
        evaluations.append({"strength": strength, **{k: float(v) for k, v in (extra or {}).items()}, "chi2": value,
                            "error": result.error()})
        if extra is None:
            cache[strength] = (value, result)
        return value, result

    span = effect.probe - effect.null
    trial = [effect.null + m * span for m in SCAN_MULTIPLES]
    if start is not None and start != effect.null:
        trial = sorted(set(trial + [float(start)]), key=lambda s: abs(s - effect.null))
    trial = sorted({float(np.clip(s, lo, hi)) for s in trial if np.clip(s, lo, hi) != effect.null}, key=lambda s: abs(s - effect.null))
    points = [(effect.null, chi2(before))] + [(s, evaluate(s)[0]) for s in trial]
    points.sort(key=lambda p: abs(p[0] - effect.null))
    best = min(range(len(points)), key=lambda i: points[i][1])
    if 0 < best < len(points) - 1:
        xs = [points[best - 1][0], points[best][0], points[best + 1][0]]
        vertex = _parabola_vertex(xs, [points[best - 1][1], points[best][1], points[best + 1][1]])
        if vertex is not None and min(xs) < vertex < max(xs):
            points.append((float(vertex), evaluate(vertex)[0]))
    strength, value = min(points, key=lambda p: p[1])
    if strength == effect.null:
        after_chi2, after = value, before
    else:
        after_chi2, after = evaluate(strength)
    base_changes = {}
    if retune:
        base_changes, after, after_chi2 = _retune(scene, targets, executor, {key: strength}, after, after_chi2, retune, evaluations,
                                                   model_seeds)
    new_scene = scene.with_overrides({key: strength} | base_changes) if strength != effect.null else scene.with_overrides(base_changes)
    far = hi if effect.probe > effect.null else lo
    return AddEffectOutcome(effect.name, effect.strength, strength, base_changes, before, after, evaluations, new_scene,
                            expected_error_drop, bound_reached=far if strength == far else None)


def _retune(scene, targets, executor, fixed: dict, current: Comparison, current_chi2: float, names: Sequence[str], evaluations,
            model_seeds: int = 1):
    """One Gauss-Newton step on the base parameters ``names`` at the fitted effect; kept if chi^2 falls."""
    whiten = Whitener(current.blocks)
    z = whiten(current.residuals)
    values = {p: _get_path(scene, p) for p in names}
    columns = []
    for p in names:
        step = values[p] * DEFAULT_BASE_STEP
        moved = compare(scene, targets, executor, overrides=fixed | {p: values[p] + step}, model_seeds=model_seeds)
        if len(moved.blocks) != len(current.blocks):
            raise InputError("add-effect", p, "changes which observables the simulation produces", "re-tune other parameters")
        columns.append([(q - c) / step for q, c in zip(moved.predicted, current.predicted)])
    jacobian = whiten.matrix(columns)
    delta = np.linalg.lstsq(jacobian, z, rcond=None)[0]
    proposal = {p: float(max(values[p] + d, 0.2 * values[p])) for p, d in zip(names, delta)}
    trial = compare(scene, targets, executor, overrides=fixed | proposal, model_seeds=model_seeds)
    trial_chi2 = chi2(trial)
    evaluations.append({"retune": proposal, "chi2": trial_chi2, "error": trial.error()})
    if trial_chi2 < current_chi2:
        return proposal, trial, trial_chi2
    return {}, current, current_chi2


def write_scene(path, scene, header: str = "", overwrite: bool = False) -> None:
    """Write a scene's raw table as TOML, atomically (refuses to overwrite unless asked)."""
    import tomli_w
    from ..outputs import atomic_file
    with atomic_file(path, overwrite=overwrite, suffix=".toml") as tmp:
        tmp.write_text(header + tomli_w.dumps(dict(scene.raw)))


__all__ = ["AddEffectOutcome", "add_effect", "chi2", "expected_error_drop", "write_scene"]
