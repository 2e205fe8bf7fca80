"""Parameter sweeps: one parameter at a time, or a grid, over any scene parameter, on any executor.

A sweep spec is ``name=a:b:step`` (a, a+step, ..., b inclusive) or ``name=v1,v2,...``, values in the
parameter's SI unit. ``name`` is a dotted scene path (``material.friction``, ``structure.particles``,
an effect's ``effects.<name>.<key>``) or a short alias (:data:`ALIASES`): ``kn``, ``ks``,
``stiffness`` (kn and ks together, thesis Fig. 29), ``friction``, ``density``, ``bond_strength``
(σc = τc, Eq. 4), ``volume_fraction`` (the DLCA solid fraction, by the number of particles in the
same box), ...

Every point is repeated over ``seeds`` structure seeds (``structure.seed``, +1, ...). The analysis
gives, per run and per point (mean and spread over seeds), the modulus and the stresses at 40 % and
77 % strain, and, per parameter, the slope of each against the parameter and the exponent of the
power law (the log-log slope).
"""

from __future__ import annotations

import csv
import dataclasses
import itertools
import json
import math
import re
import types
import typing
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from ..errors import InputError
from ..lab.statistics import power_law_fit
from ..scene import Scene, section_types
from .executor import Executor
from .tasks import simulate_run, simulation_job

ALIASES: dict[str, tuple[str, ...]] = {
    "kn": ("material.kn_n_per_m",),
    "ks": ("material.ks_n_per_m",),
    "stiffness": ("material.kn_n_per_m", "material.ks_n_per_m"),
    "friction": ("material.friction",),
    "density": ("material.density_kg_m3",),
    "bond_kn": ("material.bond_kn_pa_per_m",),
    "bond_ks": ("material.bond_ks_pa_per_m",),
    "bond_strength": ("material.bond_tensile_strength_pa", "material.bond_shear_strength_pa"),
    "bond_tensile_strength": ("material.bond_tensile_strength_pa",),
    "bond_shear_strength": ("material.bond_shear_strength_pa",),
    "seed": ("structure.seed",),
    "particles": ("structure.particles",),
}
"""Short names for the parameters the thesis varies (§6.3), each to the scene path(s) it sets."""

VOLUME_FRACTION = "volume_fraction"
"""Derived parameter [1]: the DLCA solid fraction N·4/3·π·E[r³]/V, set through ``structure.particles``."""

FEATURES: dict[str, str] = {
    "modulus_pa": "modulus [Pa]",
    "stress_at_40_pa": "stress at 40 % strain [Pa]",
    "stress_at_77_pa": "stress at 77 % strain [Pa]",
    "strength_pa": "strength [Pa]",
    "damage_onset_stress_pa": "stress at the onset of damage (2 % of the bonds broken) [Pa]",
    "inertial_number_elastic": "inertial number up to 4 % strain [1]",
}
"""The summary features tabulated per run, from the run's ``summary.json``."""

_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"
_RANGE = re.compile(rf"^({_NUMBER}):({_NUMBER}):({_NUMBER})$")


@dataclasses.dataclass(frozen=True)
class Vary:
    """One varied parameter: the ``name`` the user gave, the scene ``paths`` it sets, its ``values``."""

    name: str
    paths: tuple[str, ...]
    values: tuple[float, ...]
    unit: str

    def overrides(self, scene: Scene, value: float) -> dict[str, Any]:
        """The dotted-path overrides that set this parameter to ``value`` in ``scene``."""
        if self.name == VOLUME_FRACTION:
            structure = scene.structure
            particles = round(structure.particles * value / structure.volume_fraction_expected)
            return {"structure.particles": max(1, int(particles))}
        return {path: _typed(scene, path, value) for path in self.paths}


@dataclasses.dataclass(frozen=True)
class Point:
    """One run of a sweep: the varied ``settings`` (name -> value), the scene and its seed index."""

    settings: Mapping[str, float]
    seed_index: int
    scene: Scene

    @property
    def label(self) -> str:
        return ",".join(f"{k}={_short(v)}" for k, v in self.settings.items())


@dataclasses.dataclass
class SweepOutcome:
    """A finished sweep: its points, one record per point (summary + curve), and the analysis."""

    scene: Scene
    varies: list[Vary]
    grid: bool
    seeds: int
    points: list[Point]
    records: list[dict]
    runs: list[dict]            # one row per run: settings, seed, features [Pa], key
    means: list[dict]           # one row per point: settings, mean and std over seeds of each feature
    slopes: list[dict]          # one row per (parameter, feature): slope, its unit, power-law exponent
    stats: Any = None           # the executor's RunStats


# -- spec parsing ------------------------------------------------------------------------------
def parameter_fields() -> dict[str, tuple[type, str]]:
    """Every numeric scene path (``section.key``) that can be varied, with its type and unit."""
    out = {}
    for section, cls in section_types().items():
        if not dataclasses.is_dataclass(cls):
            continue
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            tp = hints[f.name]
            options = typing.get_args(tp) if typing.get_origin(tp) in (typing.Union, types.UnionType) else (tp,)
            numeric = [t for t in options if t in (int, float)]
            if numeric:
                out[f"{section}.{f.name}"] = (numeric[0], f.metadata.get("unit", ""))
    return out


def valid_names(scene: Scene | None = None) -> list[str]:
    """The aliases whose paths exist, then every variable dotted path."""
    fields = parameter_fields()
    aliases = [name for name, paths in ALIASES.items() if all(p in fields for p in paths)]
    if "structure.particles" in fields:
        aliases.append(VOLUME_FRACTION)
    return sorted(aliases) + sorted(fields)


def parse_values(text: str, source: str, name: str) -> tuple[float, ...]:
    """``a:b:step`` (inclusive of b where it falls on the grid) or ``v1,v2,...`` as floats."""
    text = text.strip()
    match = _RANGE.match(text)
    if match:
        a, b, step = (float(g) for g in match.groups())
        if not step > 0 or b < a:
            raise InputError(source, name, f"range {text!r} needs start <= stop and a step > 0",
                             "write name=START:STOP:STEP, e.g. kn=50:250:50")
        count = int(math.floor((b - a) / step + 1e-9)) + 1
        if count > 10_000:
            raise InputError(source, name, f"range {text!r} has {count} values", "use a larger step")
        return tuple(float(f"{a + k * step:.12g}") for k in range(count))
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise InputError(source, name, f"{text!r} is neither START:STOP:STEP nor a list of numbers",
                         "write e.g. friction=0.01,0.1,0.6,1.0 or kn=50:250:50 (SI units)") from None
    if not all(math.isfinite(v) for v in values):
        raise InputError(source, name, f"{text!r} contains a value that is not finite", "give finite numbers")
    return values


def parse_vary(spec: str, scene: Scene, source: str = "--vary") -> Vary:
    """Parse one ``name=values`` spec against ``scene``; every value is validated like the scene file."""
    if not isinstance(spec, str) or "=" not in spec:
        raise InputError(source, None, f"{spec!r} is not a sweep spec",
                         "write name=START:STOP:STEP or name=v1,v2,..., e.g. --vary kn=50:250:50")
    name, text = (part.strip() for part in spec.split("=", 1))
    fields = parameter_fields()
    if name == VOLUME_FRACTION:
        paths, unit = ("structure.particles",), "1"
    elif name in ALIASES and all(p in fields for p in ALIASES[name]):
        paths, unit = ALIASES[name], fields[ALIASES[name][0]][1]
    elif name in fields:
        paths, unit = (name,), fields[name][1]
    elif name.count(".") >= 2 and name.split(".")[0] in section_types():
        paths, unit = (name,), ""      # a key inside a nested table (an effect's parameter)
    else:
        raise InputError(source, name, "is not a parameter that can be varied",
                         "use one of: " + ", ".join(valid_names(scene)))
    values = parse_values(text, source, name)
    if len(set(values)) != len(values):
        raise InputError(source, name, f"{text!r} repeats a value", "give each value once")
    vary = Vary(name=name, paths=paths, values=values, unit=unit)
    if name == VOLUME_FRACTION and not all(0.0 < v < 0.74 for v in values):
        raise InputError(source, name, "volume fractions must lie in (0, 0.74)", "give e.g. 0.15,0.2,0.3")
    for value in values:
        try:
            scene.with_overrides(vary.overrides(scene, value))
        except InputError as error:
            raise InputError(source, name, f"value {_short(value)} is refused: {error.problem}", error.fix) from None
    return vary


def _typed(scene: Scene, path: str, value: float):
    kind = parameter_fields().get(path, (float, ""))[0]
    if kind is int:
        if not float(value).is_integer():
            raise InputError("--vary", path, f"needs whole numbers, got {value!r}", "give integer values")
        return int(value)
    return float(value)


def _short(value: float) -> str:
    return f"{value:.6g}"


# -- points and running ------------------------------------------------------------------------
def sweep_points(scene: Scene, varies: Sequence[Vary], grid: bool = False, seeds: int = 1) -> list[Point]:
    """The runs of a sweep: one parameter at a time (others at the scene's values) or every
    combination (``grid``), each for ``seeds`` structure seeds."""
    if not varies:
        raise InputError(scene.source, "sweep.vary", "nothing to vary", "pass --vary name=values or add [sweep] vary = [...]")
    if seeds < 1:
        raise InputError("--seeds", None, f"must be at least 1, got {seeds}", "give a positive number")
    names = [v.name for v in varies]
    if len(set(names)) != len(names):
        raise InputError("--vary", names[0], "is varied twice", "give each parameter once")
    if grid:
        combos = [dict(zip(names, values)) for values in itertools.product(*(v.values for v in varies))]
    else:
        combos = [{v.name: value} for v in varies for value in v.values]
    base_seed = scene.structure.seed
    by_name = {v.name: v for v in varies}
    points = []
    for settings in combos:
        overrides: dict[str, Any] = {}
        for name, value in settings.items():
            overrides.update(by_name[name].overrides(scene, value))
        for k in range(seeds):
            seeded = dict(overrides)
            if "structure.seed" not in seeded:
                seeded["structure.seed"] = base_seed + k
            points.append(Point(settings=settings, seed_index=k, scene=scene.with_overrides(seeded)))
    return points


def run_sweep(scene: Scene, varies: Sequence[Vary], executor: Executor, grid: bool = False,
              seeds: int = 1, task: Callable[[Mapping], dict] = simulate_run) -> SweepOutcome:
    """Run every point of the sweep on ``executor`` (cached runs are read back) and analyse it.

    ``task``: the picklable function a job's payload goes to (default: one simulation).
    """
    points = sweep_points(scene, varies, grid, seeds)
    jobs = [simulation_job(p.scene, p.label + f" seed={p.scene.structure.seed}", task) for p in points]
    records = executor.run(task, jobs, desc=f"sweep {scene.name}")
    runs = [dict(p.settings, seed=p.scene.structure.seed, key=job.key, **features(record),
                 solid_fraction=solid_fraction(record, p.scene))
            for p, job, record in zip(points, jobs, records)]
    return SweepOutcome(scene=scene, varies=list(varies), grid=grid, seeds=seeds, points=points,
                        records=records, runs=runs, means=point_means(runs, varies),
                        slopes=slopes(runs, varies, grid), stats=executor.last_stats)


def features(record: Mapping[str, Any]) -> dict[str, float]:
    """The tabulated features [Pa] of one run record (NaN where the run has none)."""
    summary = record.get("summary", {})
    return {name: _as_float(summary.get(name)) for name in FEATURES}


def solid_fraction(record: Mapping[str, Any], scene: Scene) -> float:
    """The run's solid volume fraction [1] = relative density ρ/ρs: 1 − the specimen's porosity where
    the summary reports it, else the expected N·4/3·π·E[r³]/V of its scene."""
    porosity = _as_float(record.get("summary", {}).get("porosity"))
    return 1.0 - porosity if math.isfinite(porosity) else scene.structure.volume_fraction_expected


def _as_float(value: Any) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        return float("nan")


def point_means(runs: Sequence[Mapping], varies: Sequence[Vary]) -> list[dict]:
    """Per point: the settings, the number of seeds, and mean and sample std of each feature."""
    names = [v.name for v in varies]
    groups: dict[tuple, list[Mapping]] = {}
    for run in runs:
        groups.setdefault(tuple(run.get(n) for n in names), []).append(run)
    rows = []
    for key, members in groups.items():
        row: dict[str, Any] = {n: v for n, v in zip(names, key) if v is not None}
        row["seeds"] = len(members)
        row["solid_fraction_mean"] = float(np.mean([m["solid_fraction"] for m in members]))
        for feature in FEATURES:
            values = np.array([m[feature] for m in members], dtype=float)
            row[f"{feature}_mean"] = float(np.nanmean(values)) if np.isfinite(values).any() else float("nan")
            row[f"{feature}_std"] = float(np.nanstd(values, ddof=1)) if np.isfinite(values).sum() > 1 else float("nan")
        rows.append(row)
    return rows


def slopes(runs: Sequence[Mapping], varies: Sequence[Vary], grid: bool = False) -> list[dict]:
    """Per parameter and feature: the least-squares slope [feature unit per parameter unit] and the
    power-law exponent d ln(feature) / d ln(parameter) [1].

    One parameter at a time: a line through that parameter's runs (every seed). Grid: the partial
    slopes of a multiple linear regression on all varied parameters.
    """
    rows = []
    for index, vary in enumerate(varies):
        members = [r for r in runs if vary.name in r] if not grid else list(runs)
        if len({r[vary.name] for r in members}) < 2:
            continue
        columns = [v.name for v in varies] if grid else [vary.name]
        x = np.array([[r[c] for c in columns] for r in members], dtype=float)
        col = columns.index(vary.name)
        for feature in FEATURES:
            y = np.array([r[feature] for r in members], dtype=float)
            ok = np.isfinite(y)
            if ok.sum() < 2:
                continue
            slope = _partial_slope(x[ok], y[ok], col)
            positive = ok & (y > 0) & np.all(x > 0, axis=1)
            exponent = (_partial_slope(np.log(x[positive]), np.log(y[positive]), col)
                        if positive.sum() >= 2 and len(np.unique(x[positive][:, col])) >= 2 else float("nan"))
            unit = FEATURES[feature].rsplit("[", 1)[1].rstrip("]")
            rows.append({"parameter": vary.name, "feature": feature, "slope": slope,
                         "slope_unit": f"{unit} per {vary.unit}" if vary.unit not in ("1", "-") else unit,
                         "exponent": exponent, "runs": int(ok.sum())})
    return rows


def _partial_slope(x: np.ndarray, y: np.ndarray, column: int) -> float:
    design = np.column_stack([x, np.ones(len(y))])
    coefficients, *_ = np.linalg.lstsq(design, y, rcond=None)
    return float(coefficients[column])


SCALING_REFERENCES = {
    "strength_pa": ("thesis §6.1 and Ch. 7: relative strength ∝ relative density^4.14 "
                    "(literature: 3 to 3.5)", 4.14, 4.14),
    "modulus_pa": ("literature modulus exponents of silica aerogels, 3.0 to 3.8 (thesis Ch. 2: "
                   "3.6 for the linear elastic modulus)", 3.0, 3.8),
}
"""Measured exponents that the scaling study compares with: (source, low, high)."""


def scaling_exponents(runs: Sequence[Mapping]) -> list[dict]:
    """Power-law exponents of modulus and strength against each run's solid fraction (relative
    density; ``aerowarp.lab.statistics.power_law_fit``), with the reference range of each."""
    rows = []
    for feature, (source, low, high) in SCALING_REFERENCES.items():
        pairs = [(r["solid_fraction"], r[feature]) for r in runs if r[feature] > 0 and np.isfinite(r[feature])]
        if len({x for x, _ in pairs}) < 2:
            continue
        fit = power_law_fit([x for x, _ in pairs], [y for _, y in pairs])
        rows.append({"feature": feature, "exponent": fit.exponent, "prefactor": fit.prefactor,
                     "r_squared": fit.r_squared, "runs": fit.n, "reference": source,
                     "reference_low": low, "reference_high": high})
    return rows


# -- outputs -----------------------------------------------------------------------------------
def _unit(vary: Vary) -> str:
    return "" if vary.unit in ("1", "-", "") else vary.unit


def _range(row: Mapping) -> str:
    low, high = row["reference_low"], row["reference_high"]
    return f"{low:g}" if low == high else f"{low:g}-{high:g}"


def _safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.=+-]+", "_", text).replace("=", "_")


def write_csv(path: Path, rows: Sequence[Mapping[str, Any]]) -> None:
    """Rows (dicts) as a CSV file; the columns are the union of the keys, in first-seen order."""
    columns: list[str] = []
    for row in rows:
        columns += [k for k in row if k not in columns]
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: (repr(v) if isinstance(v, float) else v) for k, v in row.items()})


def write_sweep_outputs(outcome: SweepOutcome, folder: Path) -> list[Path]:
    """Write the tables, curves, figures and ``sweep.json`` of a sweep into ``folder``; returns the
    figures written. Files: ``runs.csv`` (one row per run), ``points.csv`` (mean and spread over
    seeds), ``slopes.csv``, ``curves/<point>_seed<seed>.csv``, ``overlay_<parameter>.png``,
    ``features_<parameter>.png`` and, for a volume-fraction sweep, ``scaling.csv``/``scaling.png``."""
    from .plots import overlay_figure, panels_figure

    folder = Path(folder)
    (folder / "curves").mkdir()
    write_csv(folder / "runs.csv", outcome.runs)
    write_csv(folder / "points.csv", outcome.means)
    write_csv(folder / "slopes.csv", outcome.slopes)
    for point, record in zip(outcome.points, outcome.records):
        name = f"{_safe(point.label)}_seed{point.scene.structure.seed}.csv"
        curve = record["curve"]
        write_csv(folder / "curves" / name, [dict(zip(curve, row)) for row in zip(*curve.values())])
    figures = []
    title = outcome.scene.get("sweep").title if outcome.scene.get("sweep") else ""
    for vary in outcome.varies:
        groups: dict[float, list] = {}
        for point, record in zip(outcome.points, outcome.records):
            if vary.name in point.settings and (outcome.grid is False or len(outcome.varies) == 1):
                groups.setdefault(point.settings[vary.name], []).append(
                    (record["curve"]["strain"], record["curve"]["stress_pa"]))
        if groups:
            path = folder / f"overlay_{_safe(vary.name)}.png"
            overlay_figure([(f"{vary.name} = {_short(v)} {_unit(vary)}".rstrip(), m) for v, m in sorted(groups.items())],
                           path, title=title or f"Effect of {vary.name} on the stress-strain curve")
            figures.append(path)
        rows = [m for m in outcome.means if vary.name in m and (not outcome.grid or len(outcome.varies) == 1)]
        if len(rows) >= 2:
            path = folder / f"features_{_safe(vary.name)}.png"
            panels_figure([r[vary.name] for r in rows],
                          [{"ylabel": FEATURES[f], "mean": [r[f"{f}_mean"] for r in rows],
                            "std": [r[f"{f}_std"] for r in rows]} for f in ("modulus_pa", "stress_at_77_pa")],
                          path, f"{vary.name} [{vary.unit or '?'}]", title=title)
            figures.append(path)
    summary: dict[str, Any] = {}
    fraction = next((v for v in outcome.varies if v.name == VOLUME_FRACTION), None)
    if fraction is not None:
        scaling = scaling_exponents(outcome.runs)
        write_csv(folder / "scaling.csv", scaling)
        summary["scaling"] = scaling
        means = [m for m in outcome.means if VOLUME_FRACTION in m]
        panels = [{"ylabel": FEATURES[row["feature"]], "mean": [m[f"{row['feature']}_mean"] for m in means],
                   "std": [m[f"{row['feature']}_std"] for m in means], "fit": (row["exponent"], row["prefactor"]),
                   "title": f"exponent {row['exponent']:.2f} (measured: {_range(row)})"} for row in scaling]
        if panels:
            path = folder / "scaling.png"
            panels_figure([m["solid_fraction_mean"] for m in means], panels, path,
                          "solid volume fraction = relative density [1]", title=title, loglog=True)
            figures.append(path)
    stats = outcome.stats
    summary.update({
        "scene": outcome.scene.source, "name": outcome.scene.name,
        "vary": [{"name": v.name, "paths": list(v.paths), "values": list(v.values), "unit": v.unit} for v in outcome.varies],
        "grid": outcome.grid, "seeds": outcome.seeds, "runs": len(outcome.points),
        "executor": dataclasses.asdict(stats) if stats is not None else None,
        "slopes": outcome.slopes,
    })
    with open(folder / "sweep.json", "w") as handle:
        json.dump(summary, handle, indent=2, default=float)
        handle.write("\n")
    return figures
