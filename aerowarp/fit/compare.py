"""Compare a scene with measurements: simulate every measured test at its own conditions, align, report.

``compare(scene, dataset)`` simulates each target of the dataset (:mod:`aerowarp.fit.targets`) at its
strain rate, temperature and protocol (monotonic or cyclic compression to its largest strain, or
three-point bending of a beam to its failure strain), aligns the
simulated curve to the measured points (by strain on a monotonic curve, branch by branch between the
strain reversals on a cyclic one), computes the features where the dataset gives features (modulus,
strength, failure strain via :mod:`aerowarp.lab.compression`) and the observables beyond stress where
both sides have them, and reports the error per test, per regime (detected from the data) and per
feature. ``write_comparison`` writes ``compare.json`` and one figure per test (overlay and residual,
regimes shaded).

All simulations of a batch go through :func:`run_scenes` (the sweep :class:`~aerowarp.fit.executor.Executor`:
in-process or Dask, with the content-hash run cache).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import InputError
from ..jsonable import dumps
from ..lab import compression
from ..scene import Scene, section_types
from .error_measures import ERROR_TABLES, overall_error, regime_errors, systematic_error
from .executor import Executor
from .residuals import Block
from .tasks import simulate_record, simulation_job
from .targets import NoiseModel, Target, build_targets, simulated_targets, skipped_tests



# --- running simulations --------------------------------------------------------------------------

def condition_overrides(scene: Scene, target: Target, margin: float = 0.01) -> dict[str, Any]:
    """Dotted overrides that put ``scene``'s ``[protocol]`` at the target's conditions and loading.

    ``protocol.strain_rate_per_s`` [1/s] and ``protocol.temperature_c`` [°C] from the test; a monotonic
    test runs to its largest strain plus ``margin`` [1], rounded up to 0.01 (``target_strain``), a cyclic
    one through the measured strain reversals rounded to 0.001 (``kind = "cyclic"``, ``cyclic_strains``):
    datasets of the same design then share cached model runs. A test ``measured_after_unloading`` is
    loaded to its strain and unloaded to zero (``cyclic_strains = [strain, 0]``). A flexure test bends a beam cut from the
    scene's cell at the same density, with the test's span over thickness and a section of at least
    ``MIN_BEAM_DIAMETERS`` particle diameters (``protocols.flexure.beam_cell``).
    """
    out: dict[str, Any] = {}
    for name in ("strain_rate_per_s", "temperature_c"):
        if target.conditions.get(name) is not None:
            out[f"protocol.{name}"] = float(target.conditions[name])
    if target.kind == "cyclic_compression":
        return out | {"protocol.kind": "cyclic",
                      "protocol.cyclic_strains": [round(float(e), 3) for e in target.turning_strains]}
    strain = float(min(math.ceil(100 * (target.max_strain + margin)) / 100, 0.95))
    if target.kind == "flexure":
        from ..protocols.params import FLEXURE_MAX_STRAIN

        return out | flexure_overrides(scene, target.span_to_thickness) | {"protocol.target_strain": min(strain, FLEXURE_MAX_STRAIN)}
    if target.conditions.get("measured_after_unloading"):
        return out | {"protocol.kind": "cyclic", "protocol.cyclic_strains": [strain, 0.0]}
    return out | {"protocol.kind": "compression", "protocol.target_strain": strain}


def flexure_overrides(scene: Scene, span_to_thickness: float | None = None) -> dict[str, Any]:
    """Dotted overrides that turn ``scene`` into three-point bending of a beam cut at its density: span over
    thickness ``span_to_thickness`` [1] (default Table 5's), a section of at least ``MIN_BEAM_DIAMETERS``
    mean particle diameters (``protocols.flexure.beam_cell``)."""
    from ..api import scene_protocol
    from ..protocols.flexure import MIN_BEAM_DIAMETERS, THESIS_SPAN_TO_THICKNESS, beam_cell

    box, particles = beam_cell(scene.structure.box_m, scene.structure.particles,
                               span_to_thickness or THESIS_SPAN_TO_THICKNESS, scene_protocol(scene).span_fraction,
                               MIN_BEAM_DIAMETERS * 2.0 * scene.structure.radius_mean_m)
    return {"protocol.kind": "flexure", "protocol.lateral": "free", "structure.box_m": box, "structure.particles": particles}


def run_scenes(scenes: Sequence[Scene], executor: Executor | None = None, desc: str = "simulations",
               labels: Sequence[str] | None = None) -> list[dict]:
    """Simulate every scene (the one batch function of compare/diagnose/add-effect): records in order."""
    jobs = [simulation_job(s, labels[i] if labels else s.name, simulate_record) for i, s in enumerate(scenes)]
    if executor is None:
        with Executor(backend="serial", progress=False) as local:
            return local.run(simulate_record, jobs, desc=desc)
    return executor.run(simulate_record, jobs, desc=desc)


def scenes_for_targets(scene: Scene, targets: Sequence[Target], overrides: Mapping[str, Any] | None = None) -> list[Scene]:
    """One scene per target: ``scene`` with ``overrides`` and the target's conditions."""
    out = []
    for target in targets:
        changes = dict(overrides or {})
        changes.update(condition_overrides(scene, target))
        out.append(scene.with_overrides(changes))
    return out


# --- alignment ------------------------------------------------------------------------------------

def _segments(strain: np.ndarray) -> np.ndarray:
    """Branch index of every point: it changes at each strain reversal (aerowarp.lab.cyclic.turning_points).
    A turning point belongs to the branch it ends."""
    from ..lab.cyclic import turning_points
    idx = turning_points(strain)
    seg = np.zeros(strain.size, int)
    for k, start in enumerate(idx[1:-1], start=1):
        seg[start + 1:] = k
    return seg


def _branch_with_its_start(seg: np.ndarray, k: int) -> np.ndarray:
    """Mask of branch ``k``'s points and of the turning point it starts from, so that the branch is interpolated
    from the reversal on, as a measurement sampled along the path is."""
    mask = seg == k
    first = int(np.argmax(mask))
    if k > 0 and first > 0:
        mask[first - 1] = True
    return mask


def _interp_branch(strain: np.ndarray, values: np.ndarray, at: np.ndarray) -> np.ndarray:
    order = np.argsort(strain, kind="stable")
    return np.interp(at, strain[order], values[order])


def align_curve(sim_strain, sim_values, strain_at, cyclic: bool) -> np.ndarray:
    """Simulated values at the measured strains: by strain on the loading branch (monotonic), or branch by
    branch between strain reversals (cyclic). Beyond the simulated range the last value is held."""
    e, v, at = np.asarray(sim_strain, float), np.asarray(sim_values, float), np.asarray(strain_at, float)
    if not cyclic:
        keep = np.concatenate([[True], e[1:] > np.maximum.accumulate(e)[:-1]])
        return np.interp(at, e[keep], v[keep])
    sim_seg, meas_seg = _segments(e), _segments(at)
    out = np.empty(at.size)
    for k in np.unique(meas_seg):
        mask = meas_seg == k
        sim_mask = _branch_with_its_start(sim_seg, min(k, sim_seg.max()))
        out[mask] = _interp_branch(e[sim_mask], v[sim_mask], at[mask])
    return out


def predict_block(block: Block, target: Target, record: Mapping[str, Any]) -> np.ndarray:
    """The simulated counterpart of one block, or NaNs where the simulation does not record it."""
    curve = {k: np.asarray(v, float) for k, v in record["curve"].items()}
    strain, stress = curve["strain"], curve["stress_pa"]
    cyclic = target.kind == "cyclic_compression"
    if block.kind == "curve":
        if block.quantity not in curve:
            return np.full(block.n, np.nan)
        return align_curve(strain, curve[block.quantity], block.strain, cyclic)
    name = block.quantity
    loading = np.concatenate([[True], strain[1:] > np.maximum.accumulate(strain)[:-1]])
    e_load, s_load = strain[loading], stress[loading]
    if name in ("modulus_pa", "flexural_modulus_pa"):
        return np.array([compression.initial_modulus(e_load, s_load, target.modulus_max_strain)])
    if name in ("strength_pa", "flexural_strength_pa"):
        return np.array([compression.strength(e_load, s_load)[0]])
    if name == "failure_strain":
        return np.array([compression.failure_strain(e_load, s_load)])
    from .targets import OBSERVABLE_FEATURES
    column = OBSERVABLE_FEATURES.get(name)
    if column in curve:   # a column measured on some rows only (the surface area) is read between those rows
        values = np.asarray(curve[column], float)
        if target.conditions.get("measured_after_unloading"):   # the run ends unloaded: its last measurement
            measured = values[np.isfinite(values)]
            return np.array([measured[-1] if measured.size else np.nan])
        values = values[loading]
        measured = np.isfinite(values)
        if not measured.any():
            return np.full(block.n, np.nan)
        return np.array([np.interp(block.strain[0], e_load[measured], values[measured])])
    if column in record.get("summary", {}):
        return np.array([float(record["summary"][column])])
    return np.full(block.n, np.nan)


def predictions(targets: Sequence[Target], records: Sequence[Mapping]) -> list[np.ndarray]:
    """Per block (targets in order, their blocks in order) the simulated values."""
    out = []
    for target, record in zip(targets, records):
        out.extend(predict_block(block, target, record) for block in target.blocks)
    return out


# --- the comparison -------------------------------------------------------------------------------

@dataclasses.dataclass
class Comparison:
    """A scene against a dataset. ``blocks`` and ``predicted`` line up; ``missing``: blocks the simulation
    cannot produce (dropped from the errors)."""

    scene: Scene
    targets: list[Target]
    blocks: list[Block]
    predicted: list[np.ndarray]
    records: list[dict]
    missing: list[str]
    skipped: dict
    model_variance: list[np.ndarray] | None = None
    """Per block, the variance [unit^2] of the model's seed mean (its seeds' scatter / K); None with one seed."""

    @property
    def residuals(self) -> list[np.ndarray]:
        return [b.measured - p for b, p in zip(self.blocks, self.predicted)]

    def errors(self) -> dict:
        return regime_errors(self.blocks, self.residuals)

    def error(self, observables: bool = False) -> float:
        """Headline error [1]: mean over tests of the relative RMS error; with ``observables``, over the tests
        and every observable curve."""
        return overall_error(self.blocks, self.residuals, observables)

    def noise_rms(self) -> list[np.ndarray]:
        """Per block, the RMS [unit] a residual of pure noise has at each point: the data mean's variance plus the
        model's seed-mean variance, or, with one model seed, the blocks' own assumption that the model scatters like
        one more specimen."""
        out = []
        for k, block in enumerate(self.blocks):
            data = block.data_variance()
            model = (self.model_variance[k] if self.model_variance is not None
                     else np.maximum(np.asarray(block.sigma, float) ** 2 - data, 0.0))
            out.append(np.sqrt(data + model))
        return out

    def noise_level(self, observables: bool = False) -> float:
        """The headline error [1] the measured scatter alone gives on average (:meth:`error` of a residual whose RMS is
        :meth:`noise_rms`). An error at or below it is within the noise; with the heavy-tailed scatter of small
        specimens a typical pure-noise error is below it."""
        return overall_error(self.blocks, self.noise_rms(), observables)

    def systematic_error(self, observables: bool = False) -> float:
        """The headline error [1] beyond the noise (:func:`~aerowarp.fit.error_measures.systematic_error`): what a
        better model could still remove."""
        return systematic_error(self.blocks, self.residuals, self.noise_rms(), observables)

    def error_against(self, truth: "Comparison", observables: bool = False) -> float:
        """The headline error [1] of these predictions against another model's (``truth``, of the same dataset), in
        place of the measurements: with the same structure seeds (common random numbers) their seed scatter and the
        data's noise are both gone, and what is left is the model's own error."""
        if [(b.test_id, b.quantity) for b in self.blocks] != [(b.test_id, b.quantity) for b in truth.blocks]:
            raise ValueError("the two comparisons compare different blocks")
        return overall_error(self.blocks, [t - p for t, p in zip(truth.predicted, self.predicted)], observables)

    def features(self) -> list[dict]:
        rows = []
        for block, p in zip(self.blocks, self.predicted):
            if block.kind == "feature":
                rows.append({"test": block.test_id, "feature": block.quantity, "measured": float(block.measured[0]),
                             "simulated": float(p[0]), "sigma": float(block.sigma[0]),
                             "relative_error": float((p[0] - block.measured[0]) / block.scale), "noise": block.noise_source})
        return rows

    def report(self) -> dict:
        """JSON-ready ``compare.json`` content."""
        errors = self.errors()
        tests = []
        for target in simulated_targets(self.targets):
            tests.append({"id": target.test_id, "replicates": target.replicate_ids, "kind": target.kind,
                          "conditions": target.conditions, "max_strain": target.max_strain,
                          "regimes": target.regimes.summary() if target.regimes else {},
                          "error": errors["tests"].get(target.test_id)})
        return {"scene": self.scene.source, "error": self.error(), "tests": tests,
                "by_regime": errors["regimes"], "by_test": errors["tests"], "by_feature": errors["features"],
                "by_observable": errors["observables"],
                "features": self.features(),
                "not_compared": {"missing_in_simulation": self.missing, "skipped": self.skipped},
                "definition": "relative_rms: RMS(measured - simulated) / max|measured| per test (stress curve and features), "
                              "per regime of the stress curves, per feature (by_feature) and per observable curve (by_observable); "
                              "chi2_per_point: mean ((measured - simulated)/sigma)^2; error: mean over tests of relative_rms"}


def comparable(blocks: Sequence[Block], predicted: Sequence[np.ndarray]) -> tuple[list[Block], list[np.ndarray], list[str]]:
    """Drop the blocks the simulation could not produce (NaN); return their names as well."""
    keep_b, keep_p, missing = [], [], []
    for block, p in zip(blocks, predicted):
        if np.all(np.isfinite(p)):
            keep_b.append(block)
            keep_p.append(p)
        else:
            missing.append(f"{block.test_id}.{block.quantity}")
    return keep_b, keep_p, missing


def load_targets(dataset_path, noise: NoiseModel = NoiseModel(), tests: list[str] | None = None) -> list[Target]:
    from ..lab.dataset import load_dataset
    targets = build_targets(load_dataset(dataset_path), noise, tests)
    if not simulated_targets(targets):
        raise InputError(str(dataset_path), "test", "no test can be compared with a simulation",
                         "give compression, cyclic_compression or flexure tests with a curve or modulus/strength/failure-strain features")
    return targets


def model_seeds_of(scene: Scene, count: int) -> list[int]:
    """The structure seeds [1] of the model's ``count`` specimens: the scene's own seed, then the next ones."""
    return [int(scene.structure.seed) + j for j in range(max(int(count), 1))]


def compare(scene: Scene, targets: Sequence[Target], executor: Executor | None = None,
            overrides: Mapping[str, Any] | None = None, model_seeds: int = 1) -> Comparison:
    """Simulate every target at its conditions and line the predictions up with the measured blocks.

    ``model_seeds`` [1]: the model is the mean of this many structure realisations (seeds
    :func:`model_seeds_of`; common random numbers: the same seeds for every scene compared)."""
    sims = simulated_targets(list(targets))
    seeds = model_seeds_of(scene, model_seeds)
    scenes = [s for seed in seeds for s in scenes_for_targets(scene, sims, dict(overrides or {}) | {"structure.seed": seed})]
    records = run_scenes(scenes, executor, desc="compare", labels=[f"{t.test_id} seed {seed}" for seed in seeds for t in sims])
    per_seed = [predictions(sims, records[j * len(sims):(j + 1) * len(sims)]) for j in range(len(seeds))]
    mean = [np.mean([p[b] for p in per_seed], axis=0) for b in range(len(per_seed[0]))]
    every_block = [b for t in sims for b in t.blocks]
    blocks, predicted, missing = comparable(every_block, mean)
    model_variance = None
    if len(seeds) > 1:
        kept = {id(b) for b in blocks}
        model_variance = [np.var([p[k] for p in per_seed], axis=0, ddof=1) / len(seeds)
                          for k, b in enumerate(every_block) if id(b) in kept]
    return Comparison(scene, list(targets), blocks, predicted, records[:len(sims)], missing, skipped_tests(list(targets)),
                      model_variance)


# --- output ---------------------------------------------------------------------------------------

REGIME_COLOURS = {"elastic": "#cfe8ff", "yield": "#ffe3b3", "plateau": "#e6f5d0", "densification": "#f6d0e6",
                  "softening": "#eeeeee", "unloading": "#fff7bc"}


def plot_target(path: Path, target: Target, blocks: Sequence[Block], predicted: Sequence[np.ndarray], record: Mapping) -> None:
    """Overlay (measured, replicates, simulated) and residual, with the detected regimes shaded."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    observed = [(b, p) for b, p in zip(blocks, predicted) if b.kind == "curve" and b.quantity != "stress_pa"]
    fig, axes = plt.subplots(2 + len(observed), 1, figsize=(7, 6 + 1.6 * len(observed)), sharex=True,
                             gridspec_kw={"height_ratios": [3, 1.3] + [1.3] * len(observed)})
    top, bottom = axes[0], axes[1]
    for ax, (block, p) in zip(axes[2:], observed):
        ax.plot(block.strain, block.measured, "k.", ms=3)
        ax.plot(record["curve"]["strain"], record["curve"][block.quantity], "C3-", lw=1.0)
        ax.fill_between(block.strain, block.measured - block.sigma, block.measured + block.sigma, color="C0", alpha=0.2)
        ax.set_ylabel(f"{block.quantity} [1]", fontsize=7)
    stress = next(((b, p) for b, p in zip(blocks, predicted) if b.quantity == "stress_pa" and b.kind == "curve"), None)
    if stress is not None and target.regimes is not None:
        block, p = stress
        for name, (lo, hi) in target.regimes.bounds.items():
            for ax in (top, bottom):
                ax.axvspan(lo, hi, color=REGIME_COLOURS.get(name, "#dddddd"), alpha=0.6, lw=0)
            top.text(0.5 * (lo + hi), 0.98, name, transform=top.get_xaxis_transform(), ha="center", va="top", fontsize=7)
        for e, s in target.replicate_curves:
            top.plot(e, np.asarray(s) / 1e6, color="0.6", lw=0.6)
        top.plot(block.strain, block.measured / 1e6, "k.", ms=3, label="measured (mean)")
        sim = record["curve"]
        top.plot(sim["strain"], np.asarray(sim["stress_pa"]) / 1e6, "C3-", lw=1.2, label="simulated")
        unloading = block.labels == "unloading"
        bottom.plot(block.strain, (block.measured - p) / 1e6, "k.", ms=3)
        if unloading.any():
            bottom.plot(block.strain[unloading], (block.measured - p)[unloading] / 1e6, "o", mfc="none", mec="C1", ms=4, label="unloading")
        bottom.fill_between(block.strain, -block.sigma / 1e6, block.sigma / 1e6, color="C0", alpha=0.2, label="noise (1 sigma)")
        bottom.axhline(0, color="k", lw=0.5)
    else:   # features only: the simulated curve they were read from
        sim = record["curve"]
        top.plot(sim["strain"], np.asarray(sim["stress_pa"]) / 1e6, "C3-", lw=1.2, label="simulated")
    features = [(b, p) for b, p in zip(blocks, predicted) if b.kind == "feature"]
    if features:
        lines = [f"{b.quantity}: measured {b.measured[0]:.4g} ± {b.sigma[0]:.2g}, simulated {p[0]:.4g}" for b, p in features]
        top.text(0.02, 0.85, "\n".join(lines), transform=top.transAxes, fontsize=7, va="top",
                 bbox=dict(facecolor="white", alpha=0.8, lw=0))
    conditions = ", ".join(f"{k}={v:g}" for k, v in target.conditions.items() if isinstance(v, (int, float)))
    top.set_title(f"{target.test_id} ({target.kind}; {conditions})", fontsize=9)
    top.set_ylabel("stress [MPa]")
    bottom.set_ylabel("measured - sim [MPa]")
    axes[-1].set_xlabel("strain [1]")
    top.legend(fontsize=7, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_comparison(comparison: Comparison, folder: Path) -> list[Path]:
    """``compare.json`` and ``<test>.png`` for each simulated target, into an existing folder."""
    folder = Path(folder)
    written = []
    report = comparison.report()
    (folder / "compare.json").write_text(dumps(report, indent=2) + "\n")
    written.append(folder / "compare.json")
    sims = simulated_targets(comparison.targets)
    for target, record in zip(sims, comparison.records):
        pairs = [(b, p) for b, p in zip(comparison.blocks, comparison.predicted) if b.test_id == target.test_id]
        path = folder / f"{_safe(target.test_id)}.png"
        plot_target(path, target, [b for b, _ in pairs], [p for _, p in pairs], record)
        written.append(path)
    return written


def _safe(text: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in text)


def error_table(errors: Mapping[str, Any]) -> str:
    """A readable table of relative RMS errors by test, by regime, by feature and by observable."""
    rows = [(f"{title} {name}", e) for title, key in ERROR_TABLES
            for name, e in sorted(errors.get(key, {}).items())]
    width = max([34] + [len(where) + 2 for where, _ in rows])
    lines = [f"{'where':<{width}}{'rel. RMS':>10}{'chi2/pt':>10}{'points':>8}"]
    lines += [f"{where:<{width}}{e['relative_rms']:>10.3f}{e['chi2_per_point']:>10.2f}{e['points']:>8d}" for where, e in rows]
    return "\n".join(lines)


__all__ = ["Comparison", "compare", "load_targets", "run_scenes", "scenes_for_targets", "write_comparison",
           "align_curve", "predict_block", "predictions", "condition_overrides", "error_table", "section_types"]
