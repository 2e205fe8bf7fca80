"""Which extra test would tell two ambiguous effects apart, simulated before it is run in the laboratory.

The diagnosis groups the candidates that the data cannot tell apart. From each effect's declared ``shows_in`` it
proposes the test designs where one shows and the other does not (:func:`aerowarp.fit.verdict.separating_tests`).
A declaration is only a hypothesis. Here every design of :data:`~aerowarp.effects.base.TEST_DESIGNS` that a
simulation can stand for (:func:`planned_overrides`) is simulated on the model's structure seeds: the base model,
and each effect at the strength the diagnosis fitted (common random numbers). Each design is scored by how well
the data of ``replicates`` specimens would tell one effect from the other (:func:`separation_t`):

- Each effect's change (per seed, its run minus the base run) is whitened by the specimens' scatter: the base runs'
  spread over the seeds, with the stated measurement noise in quadrature.
- With A true, the mean of ``replicates`` specimens lands on A's prediction. The test rejects B by the distance
  between the two predictions, along their whitened difference, over the noise there: the specimens' spread (measured
  on the base seeds, plus the stated noise's covariance), the model's K seeds, and the uncertainty of B's strength
  in the diagnosis (its change there over its t). With B true, the roles swap; t [1] is the smaller of the two.
  Two effects that change the test alike, or by amounts the diagnosis cannot pin, get a small t. Against
  :data:`NO_EFFECT` t is the first alone: would the test show A at all.
- A design separates the pair from t = :data:`SEPARATES_T`.

The strengths stay where the diagnosis fitted them (within their uncertainty): the data already measured pin them,
and the base parameters. The direction is estimated from the same seeds, so t is slightly optimistic at small K.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import InputError

SEPARATES_T = 3.0
"""t [1] from which a planned test separates two effects: about the diagnosis's own naming threshold (family-wise
2.5 % over the library's candidates)."""
MARGINAL_T = 2.0
"""t [1] from which a planned test is reported as marginal (it separates them with more replicates)."""
PLANNED_STRAIN = 0.3
"""Largest strain [1] of the planned monotonic tests (as the thesis's rate and temperature tests, Figs 19-20)."""
DENSIFICATION_STRAIN = 0.77
"""Largest strain [1] of the planned test into the granular regime (the thesis's strength point, Table 2)."""
UNLOADING_PATH = (0.3, 0.15, 0.6, 0.45)
"""Strain reversals [1] of the planned cyclic test: unloading from 30 % and 60 % (thesis Fig. 17), half way down."""
FLEXURE_STRAIN = 0.15
"""Bending strain [1] of the planned three-point bending test: past the peak load of a DLCA beam."""
SURFACE_AREA_STRAINS = (0.3, 0.45, 0.77)
"""Strains [1] at which the planned BET surface area is read (thesis Table 4)."""
RATE_FACTOR = 100.0
"""Strain rate of the planned rate test over the reference rate [1] (thesis Fig. 19: 100x)."""
CURVE_POINTS = 60
"""Points [1] on which a planned curve is compared."""


def planned_overrides(scene, design: str) -> dict:
    """Dotted overrides [SI] that turn ``scene`` into the planned test of ``design`` (a key of TEST_DESIGNS)."""
    from ..effects.library import LIQUID_NITROGEN_C, THESIS_REFERENCE_RATE_PER_S
    from .compare import flexure_overrides
    reference = {"protocol.strain_rate_per_s": THESIS_REFERENCE_RATE_PER_S, "protocol.temperature_c": 21.0}

    def monotonic(strain: float, **conditions) -> dict:
        return reference | {"protocol.kind": "compression", "protocol.target_strain": strain} | {
            f"protocol.{k}": v for k, v in conditions.items()}

    designs = {
        "room_temperature": lambda: monotonic(PLANNED_STRAIN),
        "detachments": lambda: monotonic(PLANNED_STRAIN),
        "rate_sweep": lambda: monotonic(PLANNED_STRAIN, strain_rate_per_s=RATE_FACTOR * THESIS_REFERENCE_RATE_PER_S),
        "cryogenic": lambda: monotonic(PLANNED_STRAIN, temperature_c=LIQUID_NITROGEN_C),
        "densification": lambda: monotonic(DENSIFICATION_STRAIN),
        "surface_area": lambda: monotonic(DENSIFICATION_STRAIN),
        "unloading": lambda: reference | {"protocol.kind": "cyclic", "protocol.cyclic_strains": list(UNLOADING_PATH)},
        "flexure": lambda: reference | flexure_overrides(scene) | {"protocol.target_strain": FLEXURE_STRAIN},
    }
    if design not in designs:
        raise InputError("--designs", None, f"{design!r} is no planned test design", f"use any of {', '.join(designs)}")
    return designs[design]()


PLANNED_DESIGNS = ("room_temperature", "rate_sweep", "cryogenic", "unloading", "densification", "surface_area",
                   "detachments", "flexure")
"""The designs :func:`planned_overrides` can simulate, in the order they are reported."""


def planned_quantity(design: str) -> str:
    """What the planned test of ``design`` measures: a curve column, or a run-summary value."""
    return {"surface_area": "specific_surface_area_m2_per_kg", "detachments": "detachments"}.get(design, "stress_pa")


def observed(record: dict, design: str) -> tuple[np.ndarray, np.ndarray]:
    """(coordinate, values) that the planned test of ``design`` measures in one run ``record``: the stress on
    :data:`CURVE_POINTS` points of the strain path [1], the surface area [m^2/kg] at :data:`SURFACE_AREA_STRAINS`,
    or the count of detached fragments [1] at the end of the test."""
    from .residuals import path_coordinate
    quantity = planned_quantity(design)
    strain = np.asarray(record["curve"]["strain"], float)
    if quantity == "detachments":
        return strain[-1:], np.array([float(record["summary"].get("detachments", 0))])
    values = np.asarray(record["curve"][quantity], float)
    if quantity == "stress_pa":
        x = path_coordinate(strain)
        grid = np.linspace(x[0], x[-1], CURVE_POINTS + 1)[1:]
        return grid, np.interp(grid, x, values)
    finite = np.isfinite(values)
    at = np.asarray(SURFACE_AREA_STRAINS)
    return at, np.interp(at, strain[finite], values[finite])


def measurement_covariance(coordinate: np.ndarray, scale: np.ndarray, noise_rel: float, correlation: float) -> np.ndarray:
    """Covariance of the stated measurement noise: ``noise_rel`` [1] of ``scale`` at each point, correlated as
    exp(-|dx| / ``correlation``) along ``coordinate`` [1] (independent where ``correlation`` is 0)."""
    sd = noise_rel * np.abs(scale)
    if correlation > 0:
        rho = np.exp(-np.abs(coordinate[:, None] - coordinate[None, :]) / correlation)
    else:
        rho = np.eye(coordinate.size)
    return rho * np.outer(sd, sd)


def separation_t(base: np.ndarray, a: np.ndarray, b: np.ndarray, replicates: int, noise_cov: np.ndarray,
                 strength_t: tuple[float, float] = (math.inf, math.inf)) -> tuple[float, float]:
    """(t with A true, t with B true) [1] of a planned test: how far apart the mean of ``replicates`` specimens lies
    from the other effect's prediction, along the whitened difference of the two predictions, in units of the noise
    (module docstring).

    ``base``, ``a``, ``b``: (K, n) arrays of the test's quantity on the same K structure seeds (K >= 2): the model
    without the effects, with A at its strength and with B at its strength. ``noise_cov`` (n, n): the stated
    measurement noise of one specimen. ``strength_t``: each strength's own t in the diagnosis (its value over its
    standard error): the rejected effect's prediction is uncertain by its change over that t."""
    k = base.shape[0]
    sigma = np.sqrt(base.var(axis=0, ddof=1) + np.diag(noise_cov))
    sigma = np.maximum(sigma, 1e-12 * max(float(np.max(np.abs(base))), 1e-300))
    change_a, change_b = (a - base) / sigma, (b - base) / sigma
    difference = (change_a - change_b).mean(axis=0)
    length = float(np.linalg.norm(difference))
    if length == 0.0:
        return 0.0, 0.0
    u = difference / length
    specimens = ((base - base.mean(axis=0)) / sigma) @ u
    stated = float(u @ (noise_cov / np.outer(sigma, sigma)) @ u)
    noise = (float(np.var(specimens, ddof=1)) + stated) / replicates + float(np.var((change_a - change_b) @ u, ddof=1)) / k

    def t_rejecting(change: np.ndarray, t: float) -> float:
        variance = noise + (float(change.mean(axis=0) @ u) / t) ** 2
        return length / math.sqrt(variance) if variance > 0 else math.inf

    return t_rejecting(change_b, strength_t[1]), t_rejecting(change_a, strength_t[0])


def relative_change(base: np.ndarray, x: np.ndarray) -> float:
    """RMS of the seed-mean change from ``base`` to ``x`` over the RMS of the base's seed mean [1]."""
    scale = float(np.sqrt(np.mean(base.mean(axis=0) ** 2)))
    return float(np.sqrt(np.mean((x - base).mean(axis=0) ** 2))) / scale if scale > 0 else 0.0


def judge(t: float) -> str:
    """A planned test's t [1] in words."""
    return "separates" if t >= SEPARATES_T else ("marginal" if t >= MARGINAL_T else "does not separate")


@dataclasses.dataclass(frozen=True)
class EffectAt:
    """A candidate effect at a strength [its parameter's unit], and where that strength came from."""

    name: str
    strength: float
    source: str
    strength_t: float


NO_EFFECT = "none"
"""The name that stands for the model as it is in a pair: A against it asks which test would show A at all."""


def pairs_from_diagnosis(report: dict, path: str, effects: Sequence[str] | None = None) -> list[tuple[EffectAt, EffectAt]]:
    """The pairs to separate: ``effects`` (two names, the second may be :data:`NO_EFFECT`) or else every pair of the
    report's ambiguity groups, each effect at the strength the diagnosis expects (at its probe where the fit left it
    at null)."""
    from ..effects.base import get_effect
    rows = report.get("candidates") if isinstance(report, dict) else None
    if not isinstance(rows, list):
        raise InputError(path, "candidates", "is missing", "give the diagnosis.json written by 'aerowarp diagnose'")
    by_name = {r.get("effect"): r for r in rows if isinstance(r, dict)}
    if effects is not None:
        if len(effects) != 2 or effects[0] == effects[1] or effects[0] == NO_EFFECT:
            raise InputError("--effects", None, f"is {','.join(effects)}",
                             f"name two different effects, {NO_EFFECT} only second: --effects A,B or A,{NO_EFFECT}")
        names = [tuple(effects)]
    else:
        names = [tuple(s["effects"]) for g in report.get("ambiguity_groups", []) for s in g.get("separations", [])]
        if not names:
            raise InputError(path, "ambiguity_groups", "holds no ambiguous pair",
                             "name the two effects to separate with --effects A,B")

    def at(name: str) -> EffectAt:
        if name == NO_EFFECT:
            return EffectAt(NO_EFFECT, 0.0, "the model as it is", math.inf)
        effect = get_effect(name, "--effects")
        row = by_name.get(name)
        if row is None or "expected_strength" not in row:
            raise InputError(path, "candidates", f"has no row for {name}", f"diagnose with {name} among the candidates")
        if float(row.get("coefficient", 0.0)) > 0.0 and float(row.get("t", 0.0)) > 0.0:
            return EffectAt(name, float(row["expected_strength"]), "fitted by the diagnosis", float(row["t"]))
        return EffectAt(name, float(effect.probe), "its probe strength: the diagnosis fitted it at null", 1.0)

    return [(at(a), at(b)) for a, b in names]


def _label(effect: EffectAt) -> str:
    """The runs an effect of a pair is read from: its own, or the base model's for :data:`NO_EFFECT`."""
    return "base" if effect.name == NO_EFFECT else effect.name


def simulate_designs(scene, effects: Sequence[EffectAt], designs: Sequence[str], seeds: Sequence[int], executor=None) -> tuple[dict, int]:
    """Run each planned design for the base model and each effect on ``seeds``. Returns the observations
    {(design, "base" or effect name): (coordinate, values of each seed)} and the number of distinct simulations.
    An effect that does not act at a design's conditions is read from the base runs there."""
    from ..effects.base import get_effect
    from .compare import run_scenes
    from .tasks import simulate_record, simulation_job
    jobs, keys = [], []
    for design in designs:
        overrides = planned_overrides(scene, design)
        protocol = scene.with_overrides(overrides).get("protocol")
        for effect in [None, *effects]:
            if effect is not None:
                law = get_effect(effect.name)
                if not law.acts_at(protocol, law.with_strength(effect.strength)):
                    continue   # exactly the base model at these conditions
            changes = {} if effect is None else {f"effects.{effect.name}.{law.strength}": effect.strength}
            for seed in seeds:
                keys.append((design, "base" if effect is None else effect.name, seed))
                jobs.append(scene.with_overrides(overrides | changes | {"structure.seed": seed}))
    labels = [f"{d}: {v} seed {s}" for d, v, s in keys]
    records = dict(zip(keys, run_scenes(jobs, executor, desc="plan-test", labels=labels)))
    observations = {}
    for design in designs:
        for label in ["base", *(e.name for e in effects)]:
            runs = [observed(records.get((design, label, s), records[(design, "base", s)]), design) for s in seeds]
            observations[(design, label)] = (runs[0][0], np.array([v for _, v in runs]))
    return observations, len({simulation_job(j, task=simulate_record).key for j in jobs})


def score_design(design: str, a: EffectAt, b: EffectAt, observations: dict, earlier: Sequence[dict], replicates: int,
                 noise_rel: float, noise_corr_strain: float) -> dict:
    """One planned design's row for the pair (a, b): its t (:func:`separation_t`; against :data:`NO_EFFECT` the
    one with A true), the two effects' changes there, and which ``earlier`` row gave the same results."""
    quantity = planned_quantity(design)
    coordinate, base = observations[(design, "base")]
    correlation = noise_corr_strain if quantity == "stress_pa" else 0.0
    scale = np.full(base.shape[1], float(np.max(np.abs(base.mean(axis=0))))) if correlation else base.mean(axis=0)
    cov = measurement_covariance(coordinate, scale, noise_rel, correlation)
    values_a, values_b = (observations[(design, _label(e))][1] for e in (a, b))
    t_a_true, t_b_true = separation_t(base, values_a, values_b, replicates, cov, (a.strength_t, b.strength_t))
    t = t_a_true if b.name == NO_EFFECT else min(t_a_true, t_b_true)
    labels = {"base", _label(a), _label(b)}
    same = next((row["design"] for row in earlier if row["quantity"] == quantity and all(
        np.array_equal(observations[(row["design"], label)][1], observations[(design, label)][1]) for label in labels)), None)
    return {"design": design, "test": _describe(design), "quantity": quantity, "declared": _declared(a.name, b.name, design),
            "t": t, "t_a_true": t_a_true, "t_b_true": t_b_true, "judgement": judge(t),
            "change_a": relative_change(base, values_a), "change_b": relative_change(base, values_b), "same_as": same}


def plan_tests(scene, pairs: Sequence[tuple[EffectAt, EffectAt]], executor=None, designs: Sequence[str] = PLANNED_DESIGNS,
               model_seeds: int = 4, replicates: int = 10, noise_rel: float = 0.02,
               noise_corr_strain: float = 0.03) -> tuple[dict, dict]:
    """Simulate every planned design for the base model and each effect of ``pairs`` on ``model_seeds`` seeds
    (the model's own, :func:`~aerowarp.fit.compare.model_seeds_of`) and score each design for each pair
    (:func:`score_design`), with ``replicates`` specimens per test and a stated measurement noise of ``noise_rel``
    [1] of each value, correlated over ``noise_corr_strain`` [1] of strain. Returns the JSON-ready plan, best design
    first for each pair, and the observations it was scored on (:func:`simulate_designs`)."""
    from .compare import model_seeds_of
    if model_seeds < 2:
        raise InputError("--model-seeds", None, f"must be at least 2, got {model_seeds}",
                         "give 2 or more: the specimens' scatter is measured on the model's seeds")
    if replicates < 1:
        raise InputError("--replicates", None, f"must be at least 1, got {replicates}", "give the specimens per planned test")
    if noise_rel < 0 or noise_corr_strain < 0:
        raise InputError("--noise-rel", None, "noise settings must not be negative", "give --noise-rel >= 0, --noise-corr-strain >= 0")
    seeds = model_seeds_of(scene, model_seeds)
    effects = list({e.name: e for pair in pairs for e in pair if e.name != NO_EFFECT}.values())
    observations, simulations = simulate_designs(scene, effects, designs, seeds, executor)
    results = []
    for a, b in pairs:
        rows: list[dict] = []
        for design in designs:
            rows.append(score_design(design, a, b, observations, rows, replicates, noise_rel, noise_corr_strain))
        rows.sort(key=lambda r: -r["t"])
        results.append({"effects": [dataclasses.asdict(a), dataclasses.asdict(b)], "designs": rows})
    plan = {"pairs": results, "model_seeds": seeds, "replicates": replicates, "noise_rel": noise_rel,
            "noise_corr_strain": noise_corr_strain, "simulations": simulations, "scene": scene.source,
            "separates_t": SEPARATES_T, "marginal_t": MARGINAL_T}
    return plan, observations


def _describe(design: str) -> str:
    from ..effects.base import TEST_DESIGNS
    return TEST_DESIGNS.get(design, design)


def _declared(a: str, b: str, design: str) -> str:
    """Which of the two effects declares that it shows in ``design`` (``shows_in``): "a", "b", "both" or "neither"."""
    from ..effects.base import get_effect
    shows = [name != NO_EFFECT and design in get_effect(name).shows_in for name in (a, b)]
    return {(True, True): "both", (True, False): "a", (False, True): "b", (False, False): "neither"}[tuple(shows)]


def format_plan(plan: dict) -> str:
    """The plan as a readable table, best design first for each pair."""
    lines = [f"Planned tests: {plan['replicates']} specimens each, stated noise {plan['noise_rel']:.3g} of each value; "
             f"the model on seeds {plan['model_seeds'][0]}-{plan['model_seeds'][-1]} ({plan['simulations']} simulations)"]
    for pair in plan["pairs"]:
        a, b = pair["effects"]
        lines += ["", f"{a['name']} ({a['strength']:.4g}, {a['source']}) against {b['name']} ({b['strength']:.4g}, {b['source']}):",
                  f"  {'design':<18}{'t':>7}{'A true':>8}{'B true':>8}{'change A':>10}{'change B':>10}  {'declared':<9} judgement"]
        for row in pair["designs"]:
            same = f" (the same results as {row['same_as']}: neither the model nor these effects depend on its conditions)" if row["same_as"] else ""
            lines.append(f"  {row['design']:<18}{row['t']:>7.2f}{row['t_a_true']:>8.2f}{row['t_b_true']:>8.2f}"
                         f"{row['change_a']:>10.3f}{row['change_b']:>10.3f}  "
                         f"{row['declared']:<9} {row['judgement']}{same}")
        best = pair["designs"][0]
        if best["judgement"] == "separates":
            lines.append(f"  Run {best['design']}: {best['test']} (t = {best['t']:.1f} with {plan['replicates']} specimens).")
        else:
            lines.append(f"  No planned test separates them with {plan['replicates']} specimens (best: {best['design']}, "
                         f"t = {best['t']:.1f}); more specimens help as the square root of their number.")
    lines += ["", "A true: how far the test's mean lands from B's prediction, in units of the specimens' and the model's noise "
                  "and of B's strength uncertainty (B true: the same the other way); t: the smaller (against none: A true). "
                  f"A test separates the pair from t = {plan['separates_t']:g}, is marginal from {plan['marginal_t']:g}. "
                  "change: RMS change over the base's RMS. declared: which effect's shows_in names the design (a, b, both, neither)."]
    return "\n".join(lines)


PLOTTED_DESIGNS = 3
"""Planned tests [1] drawn per pair, best first."""


def plot_pair(path: Path, pair: dict, observations: dict) -> None:
    """A pair's best planned tests, one panel each: the base model and each effect, seed mean and range (stresses in
    MPa and strains in %, as in the thesis)."""
    from .plots import _pyplot
    plt = _pyplot()
    shown = [row for row in pair["designs"] if not row["same_as"]][:PLOTTED_DESIGNS]
    fig, axes = plt.subplots(1, len(shown), figsize=(4.6 * len(shown), 4.2), squeeze=False)
    labels = ["base"] + [e["name"] for e in pair["effects"] if e["name"] != NO_EFFECT]
    for ax, row in zip(axes[0], shown):
        for offset, (label, color) in enumerate(zip(labels, ("black", "tab:blue", "tab:orange"))):
            x, values = observations[(row["design"], label)]
            values = values / 1e6 if row["quantity"] == "stress_pa" else values
            mean, low, high = values.mean(axis=0), values.min(axis=0), values.max(axis=0)
            if x.size <= len(SURFACE_AREA_STRAINS):   # a few scalars: points with their seeds' range
                at = 100 * x + 0.6 * (offset - 1)
                ax.errorbar(at, mean, yerr=[mean - low, high - mean], fmt="o", color=color, label=label, capsize=3)
            else:
                ax.plot(100 * x, mean, color=color, label=label)
                ax.fill_between(100 * x, low, high, color=color, alpha=0.15)
        unit = {"stress_pa": "MPa", "specific_surface_area_m2_per_kg": "m²/kg", "detachments": "1"}[row["quantity"]]
        ax.set_xlabel("strain along the path [%]" if row["quantity"] == "stress_pa" else "strain [%]")
        ax.set_ylabel(f"{row['quantity']} [{unit}]")
        ax.set_title(f"{row['design']}: t = {row['t']:.1f} ({row['judgement']})", fontsize=10)
    axes[0][0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_plan(folder: Path, plan: dict, observations: dict) -> str:
    """Write ``plan`` into ``folder`` (plan.json, plan.txt, a figure per pair: plan_A_vs_B.png); returns the text."""
    from ..jsonable import dumps
    text = format_plan(plan)
    (folder / "plan.json").write_text(dumps(plan, indent=2) + "\n")
    (folder / "plan.txt").write_text(text + "\n")
    for pair in plan["pairs"]:
        a, b = (e["name"] for e in pair["effects"])
        plot_pair(folder / f"plan_{a}_vs_{b}.png", pair, observations)
    return text
