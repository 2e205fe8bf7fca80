"""Calibration of micro-parameters against measured features (thesis Fig. 14, §6.3).

1. First estimates from Eqs. 1-4 (:mod:`aerowarp.fit.estimates`), each printed with its equation.
2. Calibration curves: the scene run at a log-spaced range of the first fitted parameter around its
   estimate; modulus and stress at 77 % against it (thesis Figs 24, 25). Where the modulus curve
   crosses the measured modulus gives a better start.
3. Optimisation: ``scipy.optimize.least_squares`` (trust-region reflective, bounded) in the logarithm
   of the parameters, on log-ratio residuals of the features (modulus, stress at 77 %, stress at the
   onset of damage, failure strain) and of the curve where the data has one; or (without a curve)
   each parameter by a bracketed root on the feature it moves most. The Jacobian is a forward
   difference whose perturbed runs go to the executor as one batch, so they run in parallel; every
   run is cached.
4. Repeat for each structure seed; the fitted values' spread over seeds is their uncertainty.

A calibration that cannot reach the data (an error above ``tolerance`` remains, or a parameter ends
on its bound) says so in :attr:`Calibration.reached` and :attr:`Calibration.problems`; it is never
reported as a fit.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np
from scipy.optimize import brentq, least_squares, linear_sum_assignment

from ..errors import InputError
from ..lab.compression import stress_at
from ..scene import Scene
from .estimates import Estimate, first_estimates
from .executor import Executor
from .sweep import ALIASES, features as run_features, parameter_fields
from .tasks import simulate_run, simulation_job

FEATURE_NAMES = ("modulus_pa", "stress_at_77_pa", "damage_onset_stress_pa", "failure_strain")
"""Scalar features a calibration can match, as named in a run's summary and in a dataset."""

MISSING_RESIDUAL = {"damage_onset_stress_pa": 3.0}
"""Log-ratio residual of a feature the run did not produce, where it is not −3 (too low)."""

METHODS = ("auto", "brent", "least_squares")

CURVE_STRAINS = np.linspace(0.05, 0.75, 8)
"""Strains [1] at which a measured curve is compared (as stress ratios) when the data has one."""


@dataclasses.dataclass(frozen=True)
class Target:
    """What the calibration matches: measured features (SI) and optionally a curve (strain, stress [Pa])."""

    features: Mapping[str, float]
    spread: Mapping[str, float]
    curve: tuple[np.ndarray, np.ndarray] | None
    source: str


@dataclasses.dataclass(frozen=True)
class Parameter:
    """A fitted parameter: the ``name`` given, the scene ``paths`` it sets, bounds [unit] and start."""

    name: str
    paths: tuple[str, ...]
    unit: str
    lower: float
    upper: float
    start: float
    start_source: str


@dataclasses.dataclass
class SeedFit:
    """The fit on one structure seed: values [units of the parameters], final errors, runs used."""

    seed: int
    values: dict[str, float]
    relative_errors: dict[str, float]      # (simulated - measured) / measured, per feature
    at_bound: list[str]
    evaluations: int
    history: list[dict]


@dataclasses.dataclass
class Calibration:
    """The outcome: estimates, calibration curve, per-seed fits, mean values and their spread."""

    target: Target
    estimates: list[Estimate]
    parameters: list[Parameter]
    curve_parameter: str
    curve_rows: list[dict]                 # the calibration curve: parameter value, seed, features
    method: str                            # "brent" or "least_squares"
    sensitivity: list[list[float]]         # d ln(feature) / d ln(parameter) at the start, features x parameters
    pairing: dict[str, str]                # parameter -> the feature it was matched on (brent)
    fits: list[SeedFit]
    values: dict[str, float]               # mean over seeds
    spread: dict[str, float]               # sample std over seeds (NaN for one seed)
    errors: dict[str, float]               # mean over seeds of the relative error per feature
    tolerance: float
    reached: bool
    problems: list[str]
    calibrated_scene: Scene


# -- the target --------------------------------------------------------------------------------
def target_from_dataset(dataset, test_id: str | None = None, features: Sequence[str] | None = None) -> Target:
    """The target features of one compression test of an :class:`aerowarp.lab.Dataset`.

    ``stress_at_77_pa`` is the test's own if it has one, else its ``strength_pa`` when its failure
    strain is within 2 % of 77 % (the thesis's "strength at 77 %": its crosslinked specimens fail there,
    Table 1). The curve is used when the test has one.
    """
    source = str(dataset.path)
    tests = [t for t in dataset.tests if t.kind == "compression"]
    if test_id is not None:
        tests = [t for t in tests if t.id == test_id]
        if not tests:
            ids = [t.id for t in dataset.tests if t.kind == "compression"]
            raise InputError(source, "--test", f"no compression test {test_id!r}", f"use one of: {', '.join(ids)}")
    if not tests:
        raise InputError(source, None, "has no compression test", "add a [[test]] with kind = \"compression\"")
    test = tests[0]
    values = {name: f.mean for name, f in test.features.items()}
    spread = {name: f.std for name, f in test.features.items() if f.std is not None}
    if "stress_at_77_pa" not in values and "strength_pa" in values and \
            abs(values.get("failure_strain", math.nan) - 0.77) <= 0.02:
        values["stress_at_77_pa"] = values["strength_pa"]
        if "strength_pa" in spread:
            spread["stress_at_77_pa"] = spread["strength_pa"]
    curve = test.curve
    if curve is not None:
        eps, sig = (np.asarray(a, float) for a in curve)
        values.setdefault("modulus_pa", _curve_modulus(eps, sig))
        if "stress_at_77_pa" not in values and eps.max() >= 0.77:
            values["stress_at_77_pa"] = float(stress_at(eps, sig, [0.77])[0])
    wanted = list(features) if features else [f for f in FEATURE_NAMES if f in values]
    for name in wanted:
        if name not in FEATURE_NAMES:
            raise InputError("--features", name, "is not a feature a calibration can match",
                             f"use some of: {', '.join(FEATURE_NAMES)}")
        if name not in values:
            raise InputError(source, f"test {test.id}: {name}", "is not measured in this test",
                             "drop it from --features, or choose a test that has it")
    if not wanted and curve is None:
        raise InputError(source, f"test {test.id}", "has none of the features " + ", ".join(FEATURE_NAMES),
                         "add modulus_pa or a curve to the test")
    return Target(features={n: float(values[n]) for n in wanted}, spread={n: spread[n] for n in wanted if n in spread},
                  curve=curve, source=f"{source} test {test.id}")


def _curve_modulus(strain: np.ndarray, stress: np.ndarray) -> float:
    from ..lab.compression import initial_modulus

    return initial_modulus(strain, stress)


# -- the parameters ----------------------------------------------------------------------------
def resolve_parameters(scene: Scene, names: Sequence[str], estimates: Sequence[Estimate],
                       bounds_factor: float = 100.0, bounds: Mapping[str, tuple[float, float]] | None = None,
                       source: str = "--fit") -> list[Parameter]:
    """The fitted parameters: aliases (``kn``, ``bond_strength``, ...) or dotted paths, each starting at
    its first estimate (else the scene's value), bounded to [start / factor, start * factor]."""
    fields = parameter_fields()
    by_path = {e.path: e for e in estimates}
    out = []
    if not names:
        raise InputError(source, None, "names no parameter", "write e.g. --fit kn,bond_strength")
    for name in names:
        paths = ALIASES.get(name, (name,))
        if not all(p in fields for p in paths) or fields[paths[0]][0] is not float:
            valid = sorted(a for a, p in ALIASES.items() if all(q in fields and fields[q][0] is float for q in p))
            raise InputError(source, name, "is not a parameter that can be fitted",
                             "use one of: " + ", ".join(valid + sorted(p for p, (t, _) in fields.items() if t is float)))
        estimate = by_path.get(paths[0])
        section, key = paths[0].split(".", 1)
        current = getattr(scene.get(section), key, None) if scene.get(section) is not None else None
        if estimate is not None:
            start, start_source = estimate.value, estimate.source
        elif current is not None and current > 0:
            start, start_source = float(current), f"scene value of {paths[0]}"
        else:
            raise InputError(source, name, "has no first estimate and no positive value in the scene",
                             f"set {paths[0]} in the scene")
        lower, upper = (bounds or {}).get(name, (start / bounds_factor, start * bounds_factor))
        if not 0 < lower < upper:
            raise InputError("--bounds", name, f"bounds ({lower}, {upper}) are not 0 < low < high", "give LOW:HIGH")
        out.append(Parameter(name, tuple(paths), fields[paths[0]][1], float(lower), float(upper),
                             float(min(max(start, lower), upper)), start_source))
    if len({p.paths for p in out}) != len(out):
        raise InputError(source, None, "names a parameter twice", "give each parameter once")
    return out


def _overrides(parameters: Sequence[Parameter], values: Sequence[float]) -> dict[str, float]:
    return {path: float(v) for p, v in zip(parameters, values) for path in p.paths}


# -- residuals ---------------------------------------------------------------------------------
def residuals(record: Mapping[str, Any], target: Target) -> tuple[np.ndarray, dict[str, float]]:
    """Log-ratio residuals ln(simulated / measured) per feature (and per curve strain), and the
    relative errors (simulated − measured) / measured per feature. A missing or non-positive
    simulated value counts as a log-ratio of −3 (a factor of 20 too low); a damage onset the run
    never reached as +3 (the bonds are too strong to break)."""
    simulated = dict(run_features(record))
    if "failure_strain" in target.features:
        simulated["failure_strain"] = _failure_strain(record)
    res, errors = [], {}
    for name, measured in target.features.items():
        value = simulated.get(name, math.nan)
        ok = np.isfinite(value) and value > 0
        res.append(math.log(value / measured) if ok else MISSING_RESIDUAL.get(name, -3.0))
        errors[name] = (value - measured) / measured if np.isfinite(value) else math.nan
    if target.curve is not None:
        eps, sig = (np.asarray(a, float) for a in target.curve)
        strains = CURVE_STRAINS[CURVE_STRAINS <= min(eps.max(), max(record["curve"]["strain"]))]
        measured = stress_at(eps, sig, strains)
        model = stress_at(record["curve"]["strain"], record["curve"]["stress_pa"], strains)
        ok = (measured > 0) & (model > 0)
        logs = np.where(ok, np.log(np.where(ok, model, 1.0) / np.where(ok, measured, 1.0)), -3.0)
        res.extend(logs.tolist())
        errors["curve_rms"] = float(np.sqrt(np.mean((np.exp(logs) - 1.0) ** 2))) if logs.size else math.nan
    return np.asarray(res, dtype=float), errors


def _failure_strain(record: Mapping[str, Any]) -> float:
    summary = record.get("summary", {})
    if summary.get("failure_strain") is not None:
        return float(summary["failure_strain"])
    from ..lab.compression import failure_strain

    return failure_strain(record["curve"]["strain"], record["curve"]["stress_pa"])


# -- the procedure -----------------------------------------------------------------------------
class _Evaluator:
    """Runs scenes at parameter vectors (log space) through the executor, batch by batch."""

    def __init__(self, scene: Scene, parameters: Sequence[Parameter], target: Target, executor: Executor,
                 seed: int, task: Callable):
        self.scene, self.parameters, self.target = scene, parameters, target
        self.executor, self.seed, self.task = executor, seed, task
        self.history: list[dict] = []

    def records(self, log_points: Sequence[np.ndarray]) -> list[dict]:
        jobs = []
        for z in log_points:
            values = np.exp(np.asarray(z, float))
            scene = self.scene.with_overrides({**_overrides(self.parameters, values), "structure.seed": self.seed})
            jobs.append(simulation_job(scene, ",".join(f"{p.name}={v:.4g}" for p, v in zip(self.parameters, values)),
                                       self.task))
        return self.executor.run(self.task, jobs, desc=f"calibrate seed {self.seed}")

    def fun(self, z: np.ndarray) -> np.ndarray:
        """Residuals at the log-parameters ``z`` (one run; logged in ``history``)."""
        record = self.records([z])[0]
        res, errors = residuals(record, self.target)
        self.history.append({**{p.name: float(v) for p, v in zip(self.parameters, np.exp(z))},
                             **{f"error_{k}": v for k, v in errors.items()}, "cost": float(0.5 * res @ res)})
        return res

    def sensitivity(self, z: np.ndarray, step: float = math.log(2.0)) -> np.ndarray:
        """d residual / d ln(parameter) by forward differences of ``step`` (one parallel batch)."""
        return self.jac(z, step)

    def jac(self, z: np.ndarray, step: float = 0.05) -> np.ndarray:
        points = [np.asarray(z, float)] + [np.asarray(z, float) + step * np.eye(len(z))[k] for k in range(len(z))]
        recs = self.records(points)
        base = residuals(recs[0], self.target)[0]
        return np.column_stack([(residuals(r, self.target)[0] - base) / step for r in recs[1:]])


def feature_names(target: Target) -> list[str]:
    """Names of the residuals, in order: the features, then ``curve@STRAIN`` for a curve."""
    names = list(target.features)
    if target.curve is not None:
        names += [f"curve@{e:.2f}" for e in CURVE_STRAINS]
    return names


def pair_features(sensitivity: np.ndarray, n_parameters: int) -> dict[int, int]:
    """Parameter index -> residual index: each parameter matched on a different feature. Of the residuals,
    the ``n_parameters`` whose sensitivity rows (d ln feature / d ln parameter) form the best-conditioned
    square system (largest |det|) are used, so a spare feature that merely follows another parameter
    is left out; within them the pairing maximises the product of the |sensitivities|
    (``scipy.optimize.linear_sum_assignment`` on their logarithms)."""
    matrix = np.nan_to_num(np.asarray(sensitivity, dtype=float))
    chosen = max(itertools.combinations(range(matrix.shape[0]), n_parameters),
                 key=lambda rows: abs(np.linalg.det(matrix[list(rows)])))
    with np.errstate(divide="ignore"):
        rows, cols = linear_sum_assignment(-np.maximum(np.log(np.abs(matrix[list(chosen)])), -1e6))
    return {int(c): int(chosen[r]) for r, c in zip(rows, cols)}


def coordinate_brent(evaluator: _Evaluator, z0: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                     pairing: Mapping[int, int], tolerance: float, max_evaluations: int,
                     passes: int = 4) -> tuple[np.ndarray, int]:
    """The thesis's iterated calibration curves: each parameter in turn (in log space) is set where
    its paired feature meets the data, by ``scipy.optimize.brentq`` inside a bracket found by
    doubling steps from the current value; passes repeat until every paired feature is within
    ``tolerance / 4`` or ``passes`` are done. Where no bracket exists inside the bounds, the
    parameter goes to the best point seen (the error that remains is reported by the caller)."""
    z = np.array(z0, dtype=float)
    evaluations = 0
    for _ in range(passes):
        for k, i in pairing.items():
            seen: dict[float, float] = {}

            def g(zk: float, k=k, i=i) -> float:
                nonlocal evaluations
                if zk not in seen:
                    point = z.copy()
                    point[k] = zk
                    seen[zk] = float(evaluator.fun(point)[i])
                    evaluations += 1
                return seen[zk]

            g0 = g(z[k])
            if abs(g0) <= math.log1p(tolerance / 4):
                continue
            bracket = _find_bracket(g, z[k], g0, lower[k], upper[k], max_evaluations)
            if bracket is None:
                z[k] = min(seen, key=lambda zk: abs(seen[zk]))
                continue
            z[k] = brentq(g, *bracket, xtol=1e-4, rtol=1e-6, maxiter=max_evaluations)
        point_errors = evaluator.fun(z)
        evaluations += 1
        if all(abs(point_errors[i]) <= math.log1p(tolerance / 4) for i in pairing.values()):
            break
    return z, evaluations


def _find_bracket(g: Callable[[float], float], z: float, g0: float, lower: float, upper: float,
                  max_steps: int) -> tuple[float, float] | None:
    """An interval around a sign change of ``g``: steps of ln 2, doubling, first up then down."""
    for direction in (+1.0, -1.0):
        previous, step = z, math.log(2.0)
        for _ in range(max_steps):
            trial = min(max(previous + direction * step, lower), upper)
            if trial == previous:
                break
            if np.sign(g(trial)) != np.sign(g0):
                return (min(previous, trial), max(previous, trial))
            previous, step = trial, 2.0 * step
    return None


def calibration_curve(scene: Scene, parameter: Parameter, executor: Executor, seeds: Sequence[int],
                      factors: Sequence[float], task: Callable = simulate_run) -> list[dict]:
    """Features at ``start * factor`` of one parameter (others at the scene's values), for each seed:
    the thesis's calibration curves (Figs 24, 25)."""
    jobs, rows = [], []
    for factor in factors:
        value = min(max(parameter.start * factor, parameter.lower), parameter.upper)
        for seed in seeds:
            s = scene.with_overrides({**{p: value for p in parameter.paths}, "structure.seed": seed})
            jobs.append(simulation_job(s, f"{parameter.name}={value:.4g} seed={seed}", task))
            rows.append({parameter.name: value, "seed": seed})
    records = executor.run(task, jobs, desc=f"calibration curve {parameter.name}")
    for row, record in zip(rows, records):
        row.update(run_features(record))
        row["failure_strain"] = _failure_strain(record)
    return rows


def _start_from_curve(rows: Sequence[Mapping], parameter: Parameter, target: Target) -> float | None:
    """Where the mean modulus against the parameter crosses the measured modulus (log-log interpolation)."""
    if "modulus_pa" not in target.features:
        return None
    xs = sorted({r[parameter.name] for r in rows})
    ys = [np.nanmean([r["modulus_pa"] for r in rows if r[parameter.name] == x]) for x in xs]
    pairs = [(math.log(x), math.log(y)) for x, y in zip(xs, ys) if np.isfinite(y) and y > 0]
    if len(pairs) < 2:
        return None
    lx, ly = np.array(pairs).T
    slope, intercept = np.polyfit(lx, ly, 1)
    if not slope > 0:
        return None
    return float(math.exp((math.log(target.features["modulus_pa"]) - intercept) / slope))


def calibrate(scene: Scene, target: Target, fit: Sequence[str], executor: Executor, seeds: int = 1,
              tolerance: float = 0.05, max_evaluations: int = 30, curve_factors: Sequence[float] = (0.25, 0.5, 1, 2, 4, 8),
              bounds: Mapping[str, tuple[float, float]] | None = None, bounds_factor: float = 100.0,
              method: str = "auto", task: Callable = simulate_run) -> Calibration:
    """The thesis's calibration procedure (Fig. 14) on ``scene`` against ``target`` (module docstring).

    ``fit``: parameter names (aliases or dotted paths); ``seeds``: structure seeds (the scene's seed,
    +1, ...); ``tolerance``: largest relative error per feature [1] that counts as reached;
    ``max_evaluations``: simulations per seed and parameter (brent) or least-squares evaluations per
    seed (each plus one batch of ``len(fit)`` runs per Jacobian); ``curve_factors``: the calibration
    curve's multiples of the first parameter's estimate; ``method``: ``brent`` (each parameter against
    the feature it moves most, by a bracketed root in log space, repeated until all match: the thesis's
    iterated calibration curves; spare features are reported, not matched), ``least_squares`` (all
    residuals at once; the default with a curve) or ``auto``.
    """
    n_residuals = len(target.features) + (len(CURVE_STRAINS) if target.curve is not None else 0)
    if n_residuals < len(fit):
        raise InputError("--fit", None, f"{len(fit)} parameters but only {n_residuals} measured features",
                         "fit fewer parameters, or give data with more features (a curve)")
    modulus = target.features.get("modulus_pa") or (_curve_modulus(*target.curve) if target.curve else None)
    strength = target.features.get("stress_at_77_pa")
    radius = scene.structure.radius_mean_m
    estimates = first_estimates(modulus, strength, radius) if modulus else []
    parameters = resolve_parameters(scene, fit, estimates, bounds_factor, bounds)
    base_seed = scene.structure.seed
    seed_list = [base_seed + k for k in range(seeds)]
    # Step 2: the calibration curves, and a better start for the first parameter where they cross the data.
    first = parameters[0]
    curve_rows = calibration_curve(scene, first, executor, seed_list, curve_factors, task)
    crossing = _start_from_curve(curve_rows, first, target)
    if crossing is not None and first.lower < crossing < first.upper:
        parameters[0] = dataclasses.replace(first, start=crossing,
                                            start_source=f"calibration curve crosses the measured modulus ({first.start_source})")
    # Step 3: the fit, per seed.
    lower = np.log([p.lower for p in parameters])
    upper = np.log([p.upper for p in parameters])
    z0 = np.clip(np.log([p.start for p in parameters]), lower + 1e-9, upper - 1e-9)
    if method == "auto":
        method = "least_squares" if target.curve is not None else "brent"
    if method not in METHODS:
        raise InputError("--method", None, f"{method!r} is not a calibration method", f"choose one of {list(METHODS)}")
    base = _Evaluator(scene, parameters, target, executor, base_seed, task)
    sensitivity = base.sensitivity(z0)
    pairing = pair_features(sensitivity, len(parameters))
    fits = []
    for seed in seed_list:
        evaluator = _Evaluator(scene, parameters, target, executor, seed, task)
        if method == "brent":
            z, evaluations = coordinate_brent(evaluator, z0, lower, upper, pairing, tolerance, max_evaluations)
        else:
            solution = least_squares(evaluator.fun, z0, jac=evaluator.jac, bounds=(lower, upper), method="trf",
                                     x_scale=1.0, xtol=1e-3, ftol=1e-4, gtol=1e-6, max_nfev=max_evaluations)
            z, evaluations = solution.x, int(solution.nfev)
        values = np.exp(z)
        _, errors = residuals(evaluator.records([z])[0], target)
        at_bound = [p.name for p, zk, lo, hi in zip(parameters, z, lower, upper) if min(zk - lo, hi - zk) < 1e-3]
        fits.append(SeedFit(seed, {p.name: float(v) for p, v in zip(parameters, values)}, errors, at_bound,
                            evaluations, evaluator.history))
    mean = {p.name: float(np.mean([f.values[p.name] for f in fits])) for p in parameters}
    spread = {p.name: float(np.std([f.values[p.name] for f in fits], ddof=1)) if len(fits) > 1 else math.nan
              for p in parameters}
    error_names = list(fits[0].relative_errors)
    errors = {n: float(np.mean([f.relative_errors[n] for f in fits])) for n in error_names}
    problems = []
    for fit_ in fits:
        worst = {n: e for n, e in fit_.relative_errors.items() if not (abs(e) <= tolerance)}
        if worst:
            problems.append(f"seed {fit_.seed}: the best reachable error is "
                            + ", ".join(f"{n} {100 * e:+.1f} %" for n, e in worst.items())
                            + f" (tolerance {100 * tolerance:g} %)")
        if fit_.at_bound:
            problems.append(f"seed {fit_.seed}: {', '.join(fit_.at_bound)} ended on its bound; "
                            "the data may lie outside what these parameters can reach (widen --bounds or fit others)")
    calibrated = scene.with_overrides(_overrides(parameters, [mean[p.name] for p in parameters]))
    return Calibration(target=target, estimates=estimates, parameters=parameters, curve_parameter=first.name,
                       curve_rows=curve_rows, method=method, sensitivity=sensitivity.tolist(),
                       pairing={parameters[k].name: feature_names(target)[i] for k, i in pairing.items()}, fits=fits, values=mean, spread=spread, errors=errors,
                       tolerance=tolerance, reached=not problems, problems=problems, calibrated_scene=calibrated)


# -- outputs -----------------------------------------------------------------------------------
def write_calibration_outputs(calibration: Calibration, folder: Path) -> list[str]:
    """Write the calibrated scene, the calibration curves (CSV + figure), estimates, the per-seed
    histories and ``calibration.json`` into ``folder``; returns the file names written."""
    import tomli_w

    from .plots import panels_figure
    from .sweep import FEATURES, write_csv

    folder = Path(folder)
    cal = calibration
    status = "REACHED" if cal.reached else "NOT REACHED: " + "; ".join(cal.problems)
    header = (f"# Calibrated by 'aerowarp calibrate' against {cal.target.source}\n# status: {status}\n"
              + "".join(f"# {name} = {cal.values[name]:.6g} +- {cal.spread[name]:.3g} (std over {len(cal.fits)} seeds)\n"
                        for name in cal.values))
    raw = {k: v for k, v in cal.calibrated_scene.raw.items()}
    (folder / "calibrated.toml").write_text(header + tomli_w.dumps(raw))
    write_csv(folder / "estimates.csv", [dataclasses.asdict(e) for e in cal.estimates])
    write_csv(folder / "calibration_curve.csv", cal.curve_rows)
    files = ["calibrated.toml", "estimates.csv", "calibration_curve.csv"]
    xs = sorted({r[cal.curve_parameter] for r in cal.curve_rows})
    panels = []
    for feature in ("modulus_pa", "stress_at_77_pa"):
        per_x = [[r[feature] for r in cal.curve_rows if r[cal.curve_parameter] == x] for x in xs]
        panels.append({"ylabel": FEATURES[feature], "mean": [np.nanmean(v) for v in per_x],
                       "std": [np.nanstd(v, ddof=1) if len(v) > 1 else 0.0 for v in per_x],
                       "target": cal.target.features.get(feature),
                       "title": "Fig. 24" if feature == "modulus_pa" else "Fig. 25"})
    unit = next(p.unit for p in cal.parameters if p.name == cal.curve_parameter)
    panels_figure(xs, panels, folder / "calibration_curves.png", f"{cal.curve_parameter} [{unit}]",
                  title=f"Calibration curves against {cal.target.source}")
    files.append("calibration_curves.png")
    for fit in cal.fits:
        write_csv(folder / f"history_seed{fit.seed}.csv", fit.history)
        files.append(f"history_seed{fit.seed}.csv")
    report = {
        "target": {"source": cal.target.source, "features": dict(cal.target.features), "spread": dict(cal.target.spread),
                   "curve": cal.target.curve is not None},
        "estimates": [dataclasses.asdict(e) for e in cal.estimates],
        "parameters": [dataclasses.asdict(p) for p in cal.parameters],
        "values": cal.values, "spread_over_seeds": cal.spread, "relative_errors": cal.errors,
        "tolerance": cal.tolerance, "reached": cal.reached, "problems": cal.problems,
        "fits": [{k: v for k, v in dataclasses.asdict(f).items() if k != "history"} for f in cal.fits],
    }
    with open(folder / "calibration.json", "w") as handle:
        json.dump(report, handle, indent=2, default=float)
        handle.write("\n")
    files.append("calibration.json")
    return files
