"""Global sensitivity: Sobol indices of the run features over a box of scene parameters.

Each ``--vary`` parameter is drawn over [min, max] of its listed values: uniformly, or uniformly in its
logarithm where it spans a decade or more (stiffnesses, strengths). The design is Saltelli's: two
scrambled Sobol' matrices A and B of ``samples`` rows (``scipy.stats.qmc.Sobol``) and, per parameter
i, A with its column i from B; that is ``samples * (d + 2)`` runs, sent to the executor as one batch.
``scipy.stats.sobol_indices`` turns their features into first-order indices S_i (the share of the
feature's variance the parameter explains alone) and total indices S_Ti (alone and through its
interactions), with 95 % bootstrap (BCa) intervals, NaN where the bootstrap is degenerate (a parameter
without effect). All runs use the scene's structure seed, so the
indices describe one structure; its seed-to-seed scatter is not part of the variance.
"""

from __future__ import annotations

import dataclasses
import json
import warnings
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np
from scipy.stats import qmc, sobol_indices

from ..errors import InputError
from ..scene import Scene
from .executor import Executor
from .sweep import FEATURES, Vary, features, parameter_fields, write_csv
from .tasks import simulate_run, simulation_job

LOG_SPAN = 10.0
"""A parameter whose max / min reaches this is sampled uniformly in its logarithm."""


@dataclasses.dataclass(frozen=True)
class Factor:
    """One sampled parameter: its :class:`Vary` and the bounds [its unit]; ``log``: log-uniform."""

    vary: Vary
    low: float
    high: float
    log: bool

    def values(self, unit_samples: np.ndarray) -> np.ndarray:
        """Map samples in [0, 1) to the parameter's range."""
        if self.log:
            return np.exp(np.log(self.low) + unit_samples * (np.log(self.high) - np.log(self.low)))
        return self.low + unit_samples * (self.high - self.low)


@dataclasses.dataclass
class SobolOutcome:
    """The design, one record per run, and one row per (feature, parameter) of indices."""

    scene: Scene
    factors: list[Factor]
    samples: int
    settings: np.ndarray          # (runs, d) parameter values [their units], A, B, then each AB_i
    records: list[dict]
    indices: list[dict]
    skipped: dict[str, str]
    stats: Any = None


def factors_of(varies: Sequence[Vary]) -> list[Factor]:
    """The sampled box: [min, max] of each vary's values (``--vary kn=50,250`` or ``kn=50:250:50``)."""
    out = []
    for vary in varies:
        low, high = min(vary.values), max(vary.values)
        if not low < high:
            raise InputError("--vary", vary.name, "needs two different values to span a range for --sobol",
                             f"give e.g. --vary {vary.name}=LOW,HIGH")
        out.append(Factor(vary, float(low), float(high), low > 0 and high / low >= LOG_SPAN))
    return out


def saltelli_design(d: int, samples: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A (n, d), B (n, d) and AB (d, n, d) in [0, 1): AB[i] is A with column i taken from B."""
    if samples < 2 or samples & (samples - 1):
        raise InputError("--sobol", None, f"must be a power of two of at least 2, got {samples}",
                         "give e.g. --sobol 16 (runs: samples x (parameters + 2))")
    both = qmc.Sobol(2 * d, scramble=True, seed=seed).random(samples)
    a, b = both[:, :d], both[:, d:]
    ab = np.repeat(a[None], d, axis=0)
    for i in range(d):
        ab[i, :, i] = b[:, i]
    return a, b, ab


def run_sobol(scene: Scene, varies: Sequence[Vary], executor: Executor, samples: int, seed: int = 0,
              task: Callable = simulate_run, bootstrap: int = 999) -> SobolOutcome:
    """Sobol indices of every sweep feature over the ``varies`` box (module docstring)."""
    factors = factors_of(varies)
    d = len(factors)
    a, b, ab = saltelli_design(d, samples, seed)
    unit = np.vstack([a, b, ab.reshape(-1, d)])
    settings = np.column_stack([f.values(unit[:, k]) for k, f in enumerate(factors)])
    fields = parameter_fields()
    for k, factor in enumerate(factors):       # whole-number parameters (structure.particles) are rounded
        if all(fields.get(path, (float, ""))[0] is int for path in factor.vary.paths):
            settings[:, k] = np.round(settings[:, k])
    jobs = []
    for row in settings:
        overrides: dict[str, Any] = {}
        for factor, value in zip(factors, row):
            overrides.update(factor.vary.overrides(scene, float(value)))
        label = ",".join(f"{f.vary.name}={v:.4g}" for f, v in zip(factors, row))
        jobs.append(simulation_job(scene.with_overrides(overrides), label, task))
    records = executor.run(task, jobs, desc=f"sobol {scene.name}")
    table = np.array([[features(r)[name] for name in FEATURES] for r in records])     # (runs, features)
    indices, skipped = [], {}
    n = samples
    for column, name in enumerate(FEATURES):
        y = table[:, column]
        if not np.all(np.isfinite(y)):
            skipped[name] = f"{int(np.sum(~np.isfinite(y)))} of {len(y)} runs have no value"
            continue
        if np.ptp(y) == 0:
            skipped[name] = "constant over the box"
            continue
        result = sobol_indices(func={"f_A": y[None, :n], "f_B": y[None, n:2 * n],
                                     "f_AB": y[2 * n:].reshape(d, 1, n)}, n=n)
        with warnings.catch_warnings(), np.errstate(invalid="ignore", divide="ignore"):
            warnings.simplefilter("ignore")          # a parameter without effect makes BCa degenerate: NaN bounds
            ci = result.bootstrap(confidence_level=0.95, n_resamples=bootstrap)
        values = {"first_order": result.first_order, "total_order": result.total_order,
                  "first_order_low": ci.first_order.confidence_interval.low,
                  "first_order_high": ci.first_order.confidence_interval.high,
                  "total_order_low": ci.total_order.confidence_interval.low,
                  "total_order_high": ci.total_order.confidence_interval.high}
        for k, factor in enumerate(factors):
            indices.append({"feature": name, "parameter": factor.vary.name,
                            **{key: float(np.ravel(v)[k]) for key, v in values.items()}})
    return SobolOutcome(scene, factors, samples, settings, records, indices, skipped, executor.last_stats)


def write_sobol_outputs(outcome: SobolOutcome, folder: Path) -> list[Path]:
    """``sobol.csv`` (indices with 95 % bootstrap intervals), ``sobol_runs.csv`` (the design and the
    features of every run), ``sobol.json`` (:func:`summary_of`) and ``sobol.png`` (first-order and total
    indices per feature); returns the figures written."""
    from .plots import _pyplot

    folder = Path(folder)
    write_csv(folder / "sobol.csv", outcome.indices)
    (folder / "sobol.json").write_text(json.dumps(summary_of(outcome), indent=2, default=float) + "\n")
    names = [f.vary.name for f in outcome.factors]
    write_csv(folder / "sobol_runs.csv", [dict(zip(names, map(float, row)), **features(record))
                                          for row, record in zip(outcome.settings, outcome.records)])
    shown = sorted({row["feature"] for row in outcome.indices}, key=list(FEATURES).index)
    if not shown:
        return []
    plt = _pyplot()
    columns = min(3, len(shown))
    rows_n = -(-len(shown) // columns)
    fig, axes = plt.subplots(rows_n, columns, figsize=(3.4 * columns + 0.8, 3.2 * rows_n), squeeze=False, sharey=True)
    for ax in axes.flat[len(shown):]:
        ax.set_visible(False)
    width = 0.38
    for ax, feature in zip(axes.flat, shown):
        rows = [r for r in outcome.indices if r["feature"] == feature]
        x = np.arange(len(rows))
        for offset, key, label in ((-width / 2, "first_order", "first order S_i"), (width / 2, "total_order", "total S_Ti")):
            values = np.array([r[key] for r in rows])
            errors = np.array([[v - r[f"{key}_low"], r[f"{key}_high"] - v] for v, r in zip(values, rows)]).T
            ax.bar(x + offset, values, width, yerr=np.clip(np.nan_to_num(errors), 0, None), capsize=3, label=label)
        ax.set_xticks(x, [r["parameter"] for r in rows], rotation=30, ha="right", fontsize=8)
        ax.set_title(FEATURES[feature].rsplit(" [", 1)[0], fontsize=8)
        ax.set_ylim(0, 1.05)
    for row in axes:
        row[0].set_ylabel("Sobol index [1]")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(f"Sobol indices, {outcome.samples} x ({len(names)} + 2) runs of {outcome.scene.name}", fontsize=9)
    fig.tight_layout()
    path = folder / "sobol.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return [path]


def summary_of(outcome: SobolOutcome) -> dict:
    """The JSON summary of a Sobol study (for ``sweep.json``)."""
    return {"scene": outcome.scene.source, "samples": outcome.samples, "runs": len(outcome.records),
            "parameters": [{"name": f.vary.name, "low": f.low, "high": f.high, "unit": f.vary.unit,
                            "sampling": "log-uniform" if f.log else "uniform"} for f in outcome.factors],
            "indices": outcome.indices, "skipped_features": outcome.skipped,
            "executor": dataclasses.asdict(outcome.stats) if outcome.stats is not None else None,
            "note": "one structure seed: the indices exclude the seed-to-seed scatter"}
