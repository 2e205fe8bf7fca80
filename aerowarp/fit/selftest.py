"""Proof on hidden effects: synthetic measurements with one effect switched on, then diagnose and add-effect.

Each case makes a dataset with the simulator itself: one effect (or none: a null case) switched on at a
random strength, on structure seeds different from the model's, with replicate specimens (one seed
each), correlated measurement noise added to each replicate curve, and each specimen's as-made BET surface
area (:data:`AS_MADE_FEATURES`). The design has three tests
(§6.1): a cyclic compression at the reference rate and room temperature (unloading loops, into the
granular regime past 60 %), a monotonic test at 100x the reference rate, and one at -196 °C. The
model (same scene, its own structure seed, no effect) is then diagnosed against the data; where an
effect is named it is added (fitted) and the error before and after is recorded, with two yardsticks free of the
fit: the *model error*, the model before and after against the simulator with the hidden mechanism at its hidden
strength on the model's own seeds (common random numbers: no data noise, no seed scatter), and the error that
simulator itself has against the data, the least any fit can reach (``error_at_hidden_strength``). Mechanisms outside the
library (:data:`OUTSIDE_MECHANISMS`: softer ball shear stiffness, shear-weak bonds and lubricated platens,
registered only to make data, and more uniform particles) check that a mechanism no candidate has is reported
as an unexplained residual, in a regime where its own noise-free signature (after projecting out the base
parameters) is significant under the design's noise; one whose signature is significant nowhere cannot be
seen by the design, and is judged like a null case (:func:`outside_outcome`). Where an outside mechanism's first
verdict blames a library effect, that effect is added and the new scene diagnosed again, the user's next turn of the
loop, judged apart.

With ``paired`` each library effect case's specimens are also measured without the effect, with the same noise draws,
and diagnosed: a paired null case, and the effect's *trace* in the data, the hidden candidate's t with the effect
minus its t without (:func:`trace_t`; t is linear in the residual, so the noise's part cancels). A case whose trace
is under the naming threshold (:func:`naming_threshold_t`) is one the diagnosis's own test would name less often
than not even on noise-free data: the summary counts it apart (``top1_accuracy_detectable``, ``undetectable``), and
gives per effect the strength at which its trace would reach the threshold (``detection_limits``, :func:`detection_limit`)
and the top-1 accuracy this power allows over the benchmark's strength draws (``top1_accuracy_at_power``,
:func:`naming_rate_at_power`).

Because the model's simulations (base, sensitivities, signatures) do not depend on the data, they are
computed once and shared by every case through the run cache.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ..effects.base import Effect, get_effect, list_effects, register_effect
from ..errors import InputError
from ..lab.dataset import FRACTION_COLUMNS, OBSERVABLE_COLUMNS
from ..scene import parse_scene
from .cache import RunCache
from .diagnose import DEFAULT_ALPHA, DEFAULT_GUARD_ALPHA
from .executor import Executor
from .test_plan import DENSIFICATION_STRAIN

CI_SCENE = {
    "name": "hidden_effects_ci",
    "description": "CI-size model for the hidden-effect self-test: 300 DLCA particles, weak bonds, 5e-12 m platen steps (~500 m/s: an inertial test, see benchmarks/README.md, Diagnosis)",
    "structure": {"particles": 300, "box_m": [7.0e-8, 7.0e-8, 7.0e-8], "seed": 1},
    "material": {"bond_tensile_strength_pa": 5.0e6, "bond_shear_strength_pa": 5.0e6},
    "protocol": {"kind": "compression", "target_strain": 0.7, "log_rows": 200, "platen_step_m": 5.0e-12},
}
"""The model scene of the self-test (seconds per run on one core)."""

DESIGN = (
    {"id": "cyclic_rt", "kind": "cyclic_compression", "strain_rate_per_s": 0.0035, "temperature_c": 21.0,
     "path": (0.25, 0.12, 0.5, 0.35, 0.7)},
    {"id": "rate_100x", "kind": "compression", "strain_rate_per_s": 0.35, "temperature_c": 21.0, "path": (0.3,)},
    {"id": "cryo", "kind": "compression", "strain_rate_per_s": 0.0035, "temperature_c": -196.0, "path": (0.3,)},
)
"""The three measured tests of every synthetic dataset."""
FLEXURE_TEST = {"id": "flexure", "kind": "flexure", "strain_rate_per_s": 0.0035, "temperature_c": 21.0, "path": (0.15,)}
"""A three-point bending test to past its peak load (Table 5's span over thickness), added to :data:`DESIGN` by
``--flexure``: on the load-bearing model ``aerowarp plan-test`` ranks it first to show closing dead ends, the
benchmark's weakest effect (t = 4.5 against 3.1 for a compression to 30 %, README "The loop", step 4). Its curve
is the stress alone (the observables are compression columns)."""

DENSIFICATION_TEST = {"id": "densification", "kind": "compression", "strain_rate_per_s": 0.0035, "temperature_c": 21.0,
                      "path": (DENSIFICATION_STRAIN,)}
"""A monotonic compression at the reference rate to the thesis's failure strain, 77 % (§6.1, Table 4), added to
:data:`DESIGN` by ``--densification``: plan-test's best design to show rolling resistance, which acts on the contacts
of the collapsing structure (its t rises steeply past 70 %). A test of its own, not a longer cyclic test: loading the
cyclic test on to 77 % multiplies its largest stress, and with it the noise of the curve's low-stress part and its
regimes (benchmarks/README.md, Diagnosis)."""


def benchmark_design(flexure: bool = False, densification: bool = False) -> tuple[dict, ...]:
    """The synthetic datasets' tests: :data:`DESIGN`, with :data:`FLEXURE_TEST` and :data:`DENSIFICATION_TEST` where asked."""
    return DESIGN + ((FLEXURE_TEST,) if flexure else ()) + ((DENSIFICATION_TEST,) if densification else ())


STRENGTH_RANGE = (0.7, 2.0)
"""A hidden effect's strength is null + u (probe - null), u log-uniform in this range (clipped to bounds),
unless :data:`THESIS_STRENGTHS` gives the effect a measured magnitude."""

THESIS_STRENGTHS = {
    "rate_dependent_bonds": (0.07, 0.15),   # thesis Fig. 19: E 128 -> 205 MPa over 100x, m = ln(205/128)/ln(100) = 0.102
    "cryogenic_bonds": (1.5, 3.5),          # thesis Fig. 20: 450/128 - 1 = 2.5 at -196 °C
}
"""Hidden strengths (log-uniform in [lo, hi], absolute) for the effects the thesis measured: its value
within a factor ~1.5 either way (docs/effects.md, "Hidden-effect benchmark")."""
OUTSIDE = "outside_ks_softening"
"""An effect outside the library (:mod:`aerowarp.fit.outside_effect`: the ball shear stiffness ks falls); importing that
module registers it, so this module names it without importing it: the library's candidates stay the built-in ones
until a self-test runs."""
SHEAR_WEAK_BONDS = "outside_shear_weak_bonds"
"""An effect outside the library (:mod:`aerowarp.fit.outside_effect`): the bond shear strength falls."""
LUBRICATED_PLATENS = "outside_lubricated_platens"
"""An effect outside the library (:mod:`aerowarp.fit.outside_effect`): the platen friction falls."""
OUTSIDE_EFFECTS = (OUTSIDE, SHEAR_WEAK_BONDS, LUBRICATED_PLATENS)
"""The outside mechanisms that are registered effects (only while a self-test runs)."""
UNIFORM_PARTICLES = "outside_uniform_particles"
"""A mechanism outside the library, in the structure rather than the laws: the primary particles are more
uniform than the model's (``structure.radius_std_m`` x (1 - strength)). An effect cannot regenerate the DLCA
structure, so the data are made with that scene change directly (:func:`hidden_overrides`)."""
UNIFORM_PARTICLES_PROBE = 0.6
"""Probe strength [1] of :data:`UNIFORM_PARTICLES` (the radius spread x 0.4), for the hidden-strength draw."""
OUTSIDE_MECHANISMS = (OUTSIDE, UNIFORM_PARTICLES, SHEAR_WEAK_BONDS, LUBRICATED_PLATENS)
"""The mechanisms outside the library, in the order ``--outside N`` cycles through them."""


def library_effects() -> list[str]:
    """The names of the registered effects but the outside ones: the diagnosis's candidates."""
    return [e.name for e in list_effects() if e.name not in OUTSIDE_EFFECTS]


def outside_effects() -> dict[str, Effect]:
    """{name: effect} of the effects outside the library (:mod:`aerowarp.fit.outside_effect`)."""
    from . import outside_effect as module
    return module.OUTSIDE_EFFECTS


@contextlib.contextmanager
def outside_registered():
    """Register the outside effects here and in every worker process started meanwhile (via the plug-in variable), and
    remove them on exit: outside a self-test, a diagnosis's candidates are the library's own."""
    import os
    from ..effects.base import PLUGIN_ENV, unregister_effect
    module, before = "aerowarp.fit.outside_effect", os.environ.get(PLUGIN_ENV)
    modules = [m for m in (before or "").split(os.pathsep) if m]
    os.environ[PLUGIN_ENV] = os.pathsep.join(modules + ([] if module in modules else [module]))
    for effect in outside_effects().values():
        register_effect(effect, replace=True)
    try:
        yield
    finally:
        for name in OUTSIDE_EFFECTS:
            unregister_effect(name)
        if before is None:
            os.environ.pop(PLUGIN_ENV, None)
        else:
            os.environ[PLUGIN_ENV] = before


@dataclasses.dataclass
class Case:
    """One self-test case: the hidden effect (None: a null case) and its strength."""

    index: int
    effect: str | None
    strength: float
    data_seed: int


DATA_SEED_BASE = 1000
"""Structure seed [1] of the first case's first replicate specimen: above the model's and its signatures' seeds."""
DATA_SEEDS_PER_TEST = 17
"""Structure seeds [1] each test of a case owns: its replicate specimens take the first ``replicates`` of them."""
MAX_DESIGN_TESTS = 6
"""Tests [1] a synthetic design may hold."""
DATA_SEEDS_PER_CASE = MAX_DESIGN_TESTS * DATA_SEEDS_PER_TEST
"""Structure seeds [1] each case owns: test j of its design takes the ``DATA_SEEDS_PER_TEST`` from j times that on.
A laboratory cuts a new specimen for every test (a compression to failure cannot be repeated), so each test's
replicates are other structures than the next test's: the data's scatter is independent from test to test, as the
diagnosis's noise terms take it (:func:`aerowarp.fit.diagnose.noise_terms`)."""
REFERENCE_DATA_SEED = DATA_SEED_BASE - DATA_SEEDS_PER_CASE
"""First structure seed [1] of draw 0's reference null dataset (:func:`outside_signature`): below every case's, above
the model's, its signatures' and their extensions'."""
SEEDS_PER_DRAW = 100_000
"""Structure seeds [1] a draw (``seed``) spans: the model's, its signatures', the reference dataset's and the data's all
move on by this much from one draw to the next (:func:`draw_model_scene`, :func:`make_cases`), so draws with different
seeds share no specimen and no model seed. A draw's null datasets are all compared with its one model mean, so pooled
false positives count independent model draws only across draws."""


def draw_model_scene(scene, seed: int = 0):
    """The model scene of draw ``seed``: its structure seed moved on by ``SEEDS_PER_DRAW seed`` (draw 0: the scene's)."""
    return scene.with_overrides({"structure.seed": int(scene.structure.seed) + SEEDS_PER_DRAW * int(seed)})


def make_cases(n_per_effect: int = 3, n_null: int = 4, outside: int = 1, seed: int = 0, effects=None) -> list[Case]:
    """Cases covering every library effect ``n_per_effect`` times, ``n_null`` null cases and ``outside`` outside-library
    ones. Case k's specimens have the structure seeds from DATA_SEED_BASE + SEEDS_PER_DRAW seed +
    DATA_SEEDS_PER_CASE k on, so two designs with the same ``seed`` share the specimens (and the noise) of their equal
    case indices and test places, and a different ``seed`` draws new ones (e.g. more null data sets, disjoint from a main run's)."""
    rng = np.random.default_rng(seed)
    cases = []
    names = library_effects() if effects is None else list(effects)
    plan = ([n for n in names for _ in range(n_per_effect)] + [None] * n_null
            + [OUTSIDE_MECHANISMS[j % len(OUTSIDE_MECHANISMS)] for j in range(outside)])
    for k, name in enumerate(plan):
        strength = 0.0
        if name is not None:
            null, probe, lo, hi = _strength_range(name)
            u = math.exp(rng.uniform(*np.log(STRENGTH_RANGE)))
            strength = null + u * (probe - null)
            if name in THESIS_STRENGTHS:   # the same draw, mapped log-uniformly onto the thesis's range
                a, b = THESIS_STRENGTHS[name]
                fraction = math.log(u / STRENGTH_RANGE[0]) / math.log(STRENGTH_RANGE[1] / STRENGTH_RANGE[0])
                strength = a * (b / a) ** fraction
            strength = float(np.clip(strength, lo, hi if hi < math.inf else 1e300))
            if name == "prune_dead_ends":
                strength = min(strength, 0.6)   # keep most of a small, nearly loop-free specimen
        cases.append(Case(k, name, strength, data_seed=DATA_SEED_BASE + SEEDS_PER_DRAW * seed + DATA_SEEDS_PER_CASE * k))
    return cases


def _strength_range(name: str) -> tuple[float, float, float, float]:
    """(null, probe, lowest, highest) strength the benchmark draws for a hidden mechanism: its parameter's bounds, at
    most 90 % of the way to an open bound (benchmark policy)."""
    if name == UNIFORM_PARTICLES:
        return 0.0, UNIFORM_PARTICLES_PROBE, 0.0, 0.9
    effect = _hidden_effect(name)
    lo, hi = effect.strength_bounds
    if effect.strength_field.metadata.get("lt") is not None:
        hi = effect.null + 0.9 * (hi - effect.null)
    return effect.null, effect.probe, lo, hi


def hidden_overrides(scene, name: str | None, strength: float) -> dict:
    """The scene changes [SI] that switch the hidden mechanism ``name`` on at ``strength`` (none for a null case)."""
    if name is None:
        return {}
    if name == UNIFORM_PARTICLES:
        return {"structure.radius_std_m": float(scene.structure.radius_std_m) * (1.0 - strength)}
    return {f"effects.{name}.{_hidden_effect(name).strength}": strength}


def _hidden_effect(name: str) -> Effect:
    return outside_effects()[name] if name in OUTSIDE_EFFECTS else get_effect(name)


def model_scene(raw: dict | None = None):
    return parse_scene(raw or CI_SCENE, "selftest-model")


def model_table(particles: int | None = None, speed_m_s: float | None = None, mass_scaling: bool = False,
                raw: dict | None = None) -> dict:
    """The model scene table ``raw`` (default :data:`CI_SCENE`) with ``particles`` balls (the box scaled to keep
    the solid fraction), optionally loaded at a platen speed [m/s] instead of its platen step, with PFC mass
    scaling of the light balls."""
    import copy
    raw = copy.deepcopy(CI_SCENE if raw is None else raw)
    for section in ("structure", "material", "protocol"):
        raw.setdefault(section, {})
    if particles is not None:
        structure = parse_scene(raw, "selftest-model").structure
        factor = (particles / structure.particles) ** (1.0 / 3.0)
        raw["structure"] |= {"particles": particles, "box_m": [edge * factor for edge in structure.box_m]}
    if speed_m_s is not None:
        raw["protocol"].pop("platen_step_m", None)
        raw["protocol"]["platen_speed_m_s"] = speed_m_s
    if mass_scaling:
        raw["material"]["mass_scaling"] = True
    return raw


def _test_overrides(test: dict, scene=None) -> dict:
    """The dotted overrides [SI] of a design test; a flexure test cuts its beam from ``scene``'s cell."""
    out = {"protocol.strain_rate_per_s": test["strain_rate_per_s"], "protocol.temperature_c": test["temperature_c"]}
    if test["kind"] == "flexure":
        from .compare import flexure_overrides
        out |= flexure_overrides(scene) | {"protocol.target_strain": test["path"][-1]}
    elif test["kind"] == "cyclic_compression":
        out |= {"protocol.kind": "cyclic", "protocol.cyclic_strains": list(test["path"])}
    else:
        out |= {"protocol.kind": "compression", "protocol.target_strain": test["path"][-1]}
    return out


def correlated_noise(rng, x: np.ndarray, amplitude: float, length: float) -> np.ndarray:
    """Gaussian noise of standard deviation ``amplitude`` with correlation exp(-|dx|/length) along ``x``."""
    cov = np.exp(-np.abs(x[:, None] - x[None, :]) / length) + 1e-9 * np.eye(x.size)
    return amplitude * (np.linalg.cholesky(cov) @ rng.normal(size=x.size))


def measured(name: str, values: np.ndarray, noise: np.ndarray) -> np.ndarray:
    """A synthetic measurement of the column ``name`` from its simulated ``values`` and a unit-scale ``noise`` draw
    [1]: the noise times the column's largest value added, except for a bond fraction
    (:data:`~aerowarp.lab.dataset.FRACTION_COLUMNS`), whose noise is relative to each value. An acoustic-emission count
    scatters with what it counts and is 0 where nothing breaks; an added noise clipped to [0, 1] would instead raise
    the fraction's mean wherever it is near 0 (in the elastic regime, by 2 standard errors in every test)."""
    if name in FRACTION_COLUMNS:
        return np.clip(values * (1.0 + noise), 0.0, 1.0)
    return values + float(np.max(np.abs(values))) * noise


REPLICATES = 10
"""Replicate specimens (structure seeds) per synthetic test."""
OBSERVED = ("lateral_strain", "broken_bond_fraction", "shear_broken_bond_fraction", "bet_surface_area_m2_per_kg")
"""What every synthetic dataset measures beside the stress by default: curve columns
(aerowarp.lab.dataset.OBSERVABLE_COLUMNS: the lateral strain, the acoustic-emission proxy of broken bonds and the
AE events classed as shear cracks) and :data:`AS_MADE_FEATURES`; () for stress only. Without the shear cracks the
bonds weak in shear (outside the library) pass for bond plasticity (benchmarks/README.md, Diagnosis, Latest)."""
OBSERVED_WITHOUT_SHEAR_CRACKS = tuple(name for name in OBSERVED if name != "shear_broken_bond_fraction")
"""What a laboratory without AE crack classification measures: the self-test's default before 2026-12-21, and the
tutorial mystery dataset's (scenes/data/mystery/make_mystery.py)."""
AS_MADE_FEATURES = {"bet_surface_area_m2_per_kg": "specific_surface_area_initial_m2_per_kg"}
"""Features measured on each specimen before its test (measured name -> the run summary's value on its first row):
the BET specific surface area of the as-made aerogel (thesis Table 4, 0 % row). A structure that differs from the
model's (other particles, pruned branches) shows here; a bond law cannot move it."""
MODEL_SEEDS = 8
"""Structure seeds [1] of the model in the diagnosis (their scatter is part of the noise). On draw 0, 24 seeds gave
7 of 20 null datasets a verdict against 4 of 20 on 8; the candidates' offsets behind both change from one draw to the
next (a draw's own model mean). On hidden-effect draw 1, 16 seeds gave the same fourteen verdicts as 8: the weak
rolling resistance it misses is bound by its signature's reliability, which the model's seeds do not change
(benchmarks/README.md, Diagnosis, session 32)."""
SIGNATURE_SEEDS = 8
"""Structure seeds [1] of the base sensitivities and the candidates' signatures in the diagnosis (a noisy signature
gets as many more, step 2)."""


def replicate_entry(folder: Path, test: dict, replicate: int, columns: dict[str, np.ndarray]) -> dict:
    """Write replicate ``replicate``'s curve of ``test`` (its id, kind, strain_rate_per_s [1/s], temperature_c [°C])
    to ``folder/ID_rN.csv``, one column per ``columns`` entry in SI units (strain first), and return its
    ``dataset.toml`` test entry: replicates after the first are ``same_as`` it."""
    csv = folder / f"{test['id']}_r{replicate}.csv"
    rows = zip(*columns.values())
    csv.write_text(",".join(columns) + "\n" + "".join(",".join(repr(float(v)) for v in row) + "\n" for row in rows))
    entry = {"id": f"{test['id']}_r{replicate}", "kind": test["kind"], "strain_rate_per_s": test["strain_rate_per_s"],
             "temperature_c": test["temperature_c"], "curve": csv.name}
    return entry | ({"same_as": f"{test['id']}_r0"} if replicate > 0 else {})


def write_dataset(folder: Path, case: Case, scene, executor, replicates: int = REPLICATES, noise_rel: float = 0.02,
                  noise_corr: float = 0.03, points: int = 100, observed: tuple[str, ...] = OBSERVED,
                  design: tuple[dict, ...] = DESIGN) -> Path:
    """Simulate the case's data (hidden effect on, data seeds) and write ``dataset.toml`` + curve CSVs: stress
    and each ``observed`` curve column, each with correlated noise of ``noise_rel`` of its own scale (:func:`measured`:
    a bond fraction's, of each value), and each
    ``observed`` as-made feature (:data:`AS_MADE_FEATURES`) of the first test's specimens, one value per specimen
    with independent noise of ``noise_rel``. Each test has its own specimens (:data:`DATA_SEEDS_PER_CASE`). ``design``:
    the tests (:data:`DESIGN`, or with :data:`FLEXURE_TEST`)."""
    import tomli_w
    from ..lab.cyclic import turning_points
    from .compare import run_scenes
    from .residuals import path_coordinate
    unknown = sorted(set(observed) - set(OBSERVABLE_COLUMNS) - set(AS_MADE_FEATURES))
    if unknown:
        raise InputError("selftest", "observables", f"{unknown[0]!r} is not a synthetic observable",
                         f"use any of {', '.join([*OBSERVABLE_COLUMNS, *AS_MADE_FEATURES])}")
    if not 1 <= replicates <= DATA_SEEDS_PER_TEST:
        raise InputError("selftest", "replicates", f"is {replicates}; a test has {DATA_SEEDS_PER_TEST} specimen seeds",
                         f"ask for 1 to {DATA_SEEDS_PER_TEST} replicates")
    if len(design) > MAX_DESIGN_TESTS:
        raise InputError("selftest", "design", f"has {len(design)} tests; a case has specimen seeds for {MAX_DESIGN_TESTS}",
                         f"design at most {MAX_DESIGN_TESTS} tests")
    folder.mkdir(parents=True, exist_ok=True)
    hidden = hidden_overrides(scene, case.effect, case.strength)
    scenes, names = [], []
    for j, test in enumerate(design):
        for r in range(replicates):
            seed = case.data_seed + DATA_SEEDS_PER_TEST * j + r
            scenes.append(scene.with_overrides(hidden | _test_overrides(test, scene) | {"structure.seed": seed}))
            names.append((test, r))
    records = run_scenes(scenes, executor, desc=f"data case {case.index}")
    rng = np.random.default_rng(case.data_seed)
    tests, as_made = [], {name: [] for name in observed if name in AS_MADE_FEATURES}
    for (test, r), record in zip(names, records):
        e = np.asarray(record["curve"]["strain"])
        x = path_coordinate(e)
        # the strain reversals stay exact, so every case's cyclic test has the same turning strains (shared model runs)
        grid = np.union1d(np.linspace(x[0], x[-1], points), x[turning_points(e)])
        columns = {"strain": np.interp(grid, x, e)}
        for name in ("stress_pa", *(o for o in observed if o in OBSERVABLE_COLUMNS and test["kind"] != "flexure")):
            values = np.interp(grid, x, np.asarray(record["curve"][name], float))
            columns[name] = measured(name, values, correlated_noise(rng, grid, noise_rel, noise_corr))
        tests.append(replicate_entry(folder, test, r, columns))
        if test is design[0]:
            for name, values in as_made.items():
                value = record["summary"].get(AS_MADE_FEATURES[name])
                if value is None:
                    raise InputError("selftest", "protocol.surface_area_rows", "is 0: the runs measure no surface area",
                                     f"leave surface_area_rows at its default, or drop {name} from the observables")
                values.append(float(value))
    if as_made:   # its own generator: the curves' noise is the same with or without these features
        noise = np.random.default_rng([case.data_seed, 1])
        tests[0]["features"] = {"applied_strain": 0.0} | {
            name: [float(v * (1.0 + noise_rel * noise.normal())) for v in values] for name, values in as_made.items()}
    path = folder / "dataset.toml"
    path.write_text(tomli_w.dumps({"name": f"hidden effect case {case.index}", "test": tests}))
    return path


def naming_threshold_t(candidates: int | None = None, alpha: float = DEFAULT_ALPHA) -> float:
    """The one-sided t [1] at which one of ``candidates`` (default: the library's, the benchmark's candidates) is
    named at family level ``alpha``: the Bonferroni bound of the diagnosis's min-P correction (which needs a little
    less where the candidates' statistics correlate)."""
    from scipy import stats
    return float(stats.norm.isf(alpha / (len(library_effects()) if candidates is None else candidates)))


def hidden_t(report: dict, effect: str) -> float:
    """The t [1] the diagnosis ``report`` gives the candidate ``effect`` (NaN where it was not a candidate)."""
    return next((float(c["t"]) for c in report["candidates"] if c["effect"] == effect), math.nan)


def trace_t(with_effect: dict, without_effect: dict, effect: str) -> float:
    """The hidden ``effect``'s trace [1] in a dataset: its candidate's t on the data with the effect minus on the same
    specimens and noise draws without it (two diagnosis reports). t = u . z / sd is linear in the residual z, so the
    noise's part cancels and what is left is the t the effect's own change of the data earns, up to the small change
    the effect makes to the replicates' scatter (sd) and to a re-measured signature (step 8)."""
    return hidden_t(with_effect, effect) - hidden_t(without_effect, effect)


def detection_limit(effect: str, strength: float, trace: float, threshold: float) -> float:
    """The strength [the effect's strength unit] at which ``effect``'s trace would reach the naming ``threshold``, from one
    case's ``trace`` at ``strength``, the trace taken as proportional to the strength's distance from null (inf where
    the trace is not positive): the smallest strength this design names more often than not."""
    null = _strength_range(effect)[0]
    return null + (strength - null) * threshold / trace if trace > 0 else math.inf


def naming_rate_at_power(detection_limits: dict[str, float], draws: int = 2000) -> dict[str, float]:
    """Per effect of ``detection_limits`` ({effect: :func:`detection_limit`}), the fraction [1] of the benchmark's
    hidden strengths (:func:`make_cases`, ``draws`` draws) that a diagnosis of this power names: P(t >= threshold)
    with t ~ N(trace, 1) and the trace proportional to the strength, trace = threshold (s - null) / (limit - null).
    Their mean over the effects is the top-1 accuracy to expect from naming each effect exactly when its t reaches
    the threshold: what the design's power allows, whatever the verdict's rules."""
    from scipy import stats
    threshold = naming_threshold_t()
    named: dict[str, list] = {name: [] for name in detection_limits}
    for seed in range(draws):
        for case in make_cases(1, 0, 0, seed=seed, effects=list(detection_limits)):
            null = _strength_range(case.effect)[0]
            trace = threshold * (case.strength - null) / (detection_limits[case.effect] - null)
            named[case.effect].append(float(stats.norm.sf(threshold - trace)))
    return {name: float(np.mean(values)) for name, values in named.items()}


def relative_drop(before: float, after: float) -> float | None:
    """1 - after / before [1]: the share of an error that add-effect removed; None where there was none to remove."""
    return 1.0 - after / before if before > 0 else None


def run_case(case: Case, scene, executor, folder: Path, add: bool = True, model_seeds: int = MODEL_SEEDS,
             signature_seeds: int = SIGNATURE_SEEDS, replicates: int = REPLICATES, observed: tuple[str, ...] = OBSERVED, extra_signature_seeds: int | None = None,
             design: tuple[dict, ...] = DESIGN, paired: bool = False) -> dict:
    """Make the case's data, diagnose, and add the named effect; the outcome as a dict. ``paired``: a library effect's
    specimens are also diagnosed without it (the module docstring): ``paired_null``, ``trace_t`` and ``detectable``."""
    from .add_effect import add_effect, expected_error_drop
    from .compare import compare, load_targets
    from .diagnose import diagnose
    started = time.perf_counter()
    dataset = write_dataset(folder / f"case_{case.index:02d}", case, scene, executor, replicates=replicates, observed=observed,
                            design=design)
    targets = load_targets(dataset)
    candidates = library_effects()

    def diagnosed(measured):
        return diagnose(scene, measured, candidates=candidates, executor=executor, model_seeds=model_seeds,
                        signature_seeds=signature_seeds, extra_signature_seeds=extra_signature_seeds)

    report = diagnosed(targets)
    verdict = report["verdict"]
    group = verdict.get("ambiguity_group") or ([verdict["effect"]] if verdict.get("effect") else [])
    out = {"case": case.index, "hidden": case.effect, "strength": case.strength, "verdict": verdict["kind"],
           "named": verdict.get("effect"), "partial": verdict.get("partial_candidate"), "group": group, "regime": verdict.get("regime"),
           "verdict_text": verdict["text"],
           "top_candidates": [(c["effect"], round(c["t"], 1), bool(c["significant"])) for c in report["candidates"][:3]],
           "diagnosed_error": report["candidates"][0]["expected_error_before"] if report["candidates"] else None,
           "signature_reliability": {c["effect"]: c["signature_reliability"] for c in report["candidates"]},
           "signature_alignment_t": {c["effect"]: c["signature_alignment_t"] for c in report["candidates"]},
           "not_resolvable": [c["effect"] for c in report["candidates"] if not c["resolvable"]],
           "signature_seeds": {c["effect"]: c["signature_seeds"] for c in report["candidates"]},
           "refinements": [{k: v for k, v in step.items() if k != "verdict_before"} for step in report.get("refinements", [])],
           "leftover_measured_again": report.get("leftover_measured_again", {}),
           "fitted_model_check": {k: v for k, v in report.get("fitted_model_check", {}).items() if k != "verdict_before"}}
    if case.effect is None:
        out["correct"] = verdict["kind"] == "none"
    elif case.effect in OUTSIDE_MECHANISMS:   # judged again against its signature once that is measured (run_selftest)
        out["correct"] = outside_outcome(out, None)["correct"]
    else:
        out["correct"] = verdict["kind"] == "effect" and verdict["effect"] == case.effect   # named, or first of its group
        out["best_candidate_correct"] = case.effect in group
        if paired:
            twin = dataclasses.replace(case, effect=None, strength=0.0)
            twin_report = diagnosed(load_targets(write_dataset(folder / f"case_{case.index:02d}_without", twin, scene, executor,
                                                               replicates=replicates, observed=observed, design=design)))
            out["paired_null"] = {"verdict": twin_report["verdict"]["kind"], "named": twin_report["verdict"].get("effect"),
                                  "verdict_text": twin_report["verdict"]["text"]}
            out["trace_t"] = trace_t(report, twin_report, case.effect)
            out["detectable"] = bool(out["trace_t"] >= naming_threshold_t())
    if add and verdict["kind"] == "effect":
        named = verdict["effect"]
        row = next(c for c in report["candidates"] if c["effect"] == named)
        outcome = add_effect(scene, named, targets, executor, start=row["expected_strength"], model_seeds=model_seeds,
                             expected_error_drop=expected_error_drop(row))
        out["error_before"], out["error_after"] = outcome.before.error(), outcome.after.error()
        out["error_drop"] = relative_drop(out["error_before"], out["error_after"]) or 0.0
        before_all, after_all = outcome.before.error(observables=True), outcome.after.error(observables=True)
        out["error_drop_with_observables"] = relative_drop(before_all, after_all) or 0.0
        out["noise_level"] = outcome.after.noise_level()
        out["systematic_error_before"], out["systematic_error_after"] = outcome.before.systematic_error(), outcome.after.systematic_error()
        out["systematic_error_drop"] = relative_drop(out["systematic_error_before"], out["systematic_error_after"])
        out["systematic_error_drop_with_observables"] = relative_drop(outcome.before.systematic_error(observables=True),
                                                                      outcome.after.systematic_error(observables=True))
        out["fitted_strength"], out["fitted_at_bound"] = outcome.strength, outcome.bound_reached is not None
        # the model's own error: against the model with the hidden mechanism (for one outside the library, how much of
        # its change the added library effect reproduces), and the error that model has against these data, the best
        # any fit can do
        truth = compare(scene, targets, executor, overrides=hidden_overrides(scene, case.effect, case.strength),
                        model_seeds=model_seeds)
        out["model_error_before"], out["model_error_after"] = outcome.before.error_against(truth), outcome.after.error_against(truth)
        out["model_error_drop"] = relative_drop(out["model_error_before"], out["model_error_after"])
        out["error_at_hidden_strength"] = truth.error()
        out["error_drop_at_hidden_strength"] = relative_drop(out["error_before"], out["error_at_hidden_strength"])
        out["expected_error_drop"] = outcome.expected_error_drop
        if case.effect in OUTSIDE_MECHANISMS:   # the user's next turn of the loop: diagnose the scene with the effect added
            second = diagnose(outcome.scene, targets, candidates=candidates, executor=executor, model_seeds=model_seeds,
                              signature_seeds=signature_seeds, extra_signature_seeds=extra_signature_seeds)["verdict"]
            out["loop"] = {"added": named, "verdict": second["kind"], "named": second.get("effect"),
                           "regime": second.get("regime"), "verdict_text": second["text"]}
    out["seconds"] = time.perf_counter() - started
    return out


def outside_signature(scene, executor, folder: Path, hidden: dict, observed: tuple[str, ...] = OBSERVED,
                      model_seeds: int = MODEL_SEEDS, signature_seeds: int = SIGNATURE_SEEDS, replicates: int = REPLICATES,
                      design: tuple[dict, ...] = DESIGN, seed: int = 0) -> list[dict]:
    """Where an outside mechanism (the scene changes ``hidden``, :func:`hidden_overrides`) makes the model fail, as the
    diagnosis would test it: per regime, the most significant (test, quantity, shape) segment of its noise-free
    signature ({regime, test, quantity, shape, t, p_corrected}), most significant first.

    The signature is the mean over the diagnosis's ``signature_seeds`` signature seeds of the change of g (the log
    statistic), the base re-tune projected out, each segment shape t-tested with this design's noise: the
    ``replicates`` specimens of draw ``seed``'s reference null dataset and the model seeds' own scatter
    (:func:`aerowarp.fit.diagnose.noise_terms`). Measured so, a shift that the specimens' correlated scatter
    makes ambiguous weighs less than in a sum of squares over the data's own 2 % noise."""
    from .compare import load_targets, predictions, run_scenes, scenes_for_targets
    from .diagnose import NoiseEstimate, base_variants, noise_terms, orthonormal_basis, residual_segments, signature_seeds_of
    from .log_scale import log_block, log_floor, log_transform
    from .residuals import Whitener
    case = Case(-1, None, 0.0, data_seed=REFERENCE_DATA_SEED + SEEDS_PER_DRAW * int(seed))
    targets = load_targets(write_dataset(folder / "outside_reference", case, scene, executor, replicates=replicates,
                                         observed=observed, design=design))
    sims = [t for t in targets if t.blocks]
    seeds = signature_seeds_of(scene, model_seeds, signature_seeds)
    variants = [{}, *base_variants(scene).values(), dict(hidden)]
    jobs = [scenes_for_targets(scene, sims, changes | {"structure.seed": seed}) for seed in seeds for changes in variants]
    records = run_scenes([one for job in jobs for one in job], executor, desc="outside signature")
    blocks = [log_block(b) for t in sims for b in t.blocks]
    floors = [log_floor(b) for t in sims for b in t.blocks]
    per_run = [predictions(sims, records[k * len(sims):(k + 1) * len(sims)]) for k in range(len(jobs))]
    logs = [[log_transform(np.nan_to_num(v), f) for v, f in zip(pred, floors)] for pred in per_run]
    by_seed = [logs[k * len(variants):(k + 1) * len(variants)] for k in range(len(seeds))]

    def mean_change(j):
        return [np.mean([seed[j][b] - seed[0][b] for seed in by_seed], axis=0) for b in range(len(blocks))]

    whiten = Whitener(blocks)
    basis = orthonormal_basis(whiten.matrix([mean_change(j) for j in range(1, len(variants) - 1)]))
    noise = NoiseEstimate(whiten, blocks, noise_terms(blocks, [seed[0] for seed in by_seed]))
    segments = residual_segments(blocks, whiten, basis, whiten(mean_change(len(variants) - 1)), noise)
    best: dict[str, dict] = {}
    for row in segments:   # sorted by p already
        best.setdefault(row["regime"], {key: row[key] for key in ("regime", "test", "quantity", "shape", "t", "p_corrected")})
    return list(best.values())


def right_regimes(signature: list[dict], alpha: float = DEFAULT_GUARD_ALPHA) -> list[str]:
    """The regimes an outside mechanism should be reported in (``signature``: :func:`outside_signature`): every one it
    breaks at the diagnosis's residual level (corrected p < ``alpha``); a mechanism that breaks every regime (the
    uniform particles) has every regime right; none: the design cannot see the mechanism (:func:`outside_outcome`)."""
    return [row["regime"] for row in signature if row["p_corrected"] < alpha]


def outside_outcome(result: dict, signature: list[dict] | None) -> dict:
    """How the diagnosis did on an outside mechanism's case ``result`` (``signature``: :func:`outside_signature`, None
    where not measured). Right: "unexplained residual" in a regime the mechanism breaks. Where its noise-free
    signature breaks no regime, the design cannot see it, the data are as good as a null case's, and right is what it
    is for a null case: "no significant missing effect". Where the signature was not measured, any unexplained residual.

    Where the first verdict named a library effect, the case also holds the loop's next turn (``result["loop"]``: the
    diagnosis of the scene with that effect added), judged the same way under "loop": whether the user who adds the
    named effect is then told that something beyond it is missing, and where. For a mechanism the design cannot see,
    adding anything was already wrong, so its loop is right only if its first verdict was. ``model_error_drop``: how
    much of the mechanism's own change of the model the added library effect reproduces, and ``fitted_at_bound``: whether
    add-effect's fit stopped at the end of its range, the hint it prints (None: nothing added)."""
    right = None if signature is None else right_regimes(signature)
    detectable = right != []

    def judged(verdict: str, regime: str | None) -> bool:
        if detectable:
            return verdict == "unexplained" and (right is None or regime in right)
        return verdict == "none"

    correct = judged(result["verdict"], result["regime"])
    loop = result.get("loop")
    return {"case": result["case"], "mechanism": result["hidden"], "verdict": result["verdict"], "regime": result["regime"],
            "detectable": detectable, "right_regimes": right, "signature": signature, "correct": correct,
            "model_error_drop": result.get("model_error_drop"), "fitted_at_bound": result.get("fitted_at_bound"),
            "loop": None if loop is None else {"added": loop["added"], "verdict": loop["verdict"], "regime": loop["regime"],
                                                "correct": judged(loop["verdict"], loop["regime"]) if detectable else correct}}


def summarize(results: list[dict], signatures: dict[int, list[dict]] | None = None) -> dict:
    """Top-1 accuracy, median error drop, false-positive rate and the outside mechanisms' outcomes (``signatures``:
    {case index: :func:`outside_signature`}, judged by :func:`outside_outcome`). The ``median_*`` drops are over the
    rightly named cases; ``median_model_error_drop_every_case`` is over every library effect's case, as a user who
    does not know the hidden effect meets them: a wrong name's own drop, and 0 where nothing was named."""
    effect_cases = [r for r in results if r["hidden"] is not None and r["hidden"] not in OUTSIDE_MECHANISMS]
    null_cases = [r for r in results if r["hidden"] is None]
    outside_cases = [r for r in results if r["hidden"] in OUTSIDE_MECHANISMS]
    named = [r for r in effect_cases if "error_drop" in r and r["correct"]]

    def median_of(key: str) -> float | None:
        """The median of ``key`` over the named cases that have it (None: none has)."""
        values = [r[key] for r in named if r.get(key) is not None]
        return float(np.median(values)) if values else None

    def model_error_drop_or_nothing_added(r: dict) -> float | None:
        """A case's model-error drop [1], a wrong name's too; 0 where no effect was named, so nothing was added."""
        return r.get("model_error_drop") if "error_drop" in r else 0.0

    every_case = [d for d in map(model_error_drop_or_nothing_added, effect_cases) if d is not None]
    added = any("error_drop" in r for r in effect_cases)   # verdicts only: add-effect never ran

    def share_within_noise(key: str) -> float | None:
        """The share [1] of the named cases that have the error ``key`` whose ``key`` is within their noise level."""
        values = [r[key] <= r["noise_level"] for r in named if r.get(key) is not None]
        return float(np.mean(values)) if values else None

    resolvable = [r for r in effect_cases if r["hidden"] not in r.get("not_resolvable", [])]
    traced = [r for r in effect_cases if "detectable" in r]
    detectable = [r for r in traced if r["detectable"]]
    paired_nulls = [r["paired_null"] for r in traced]
    threshold = naming_threshold_t()
    limits = {name: float(np.median([detection_limit(name, r["strength"], r["trace_t"], threshold)
                                     for r in traced if r["hidden"] == name]))
              for name in dict.fromkeys(r["hidden"] for r in traced)}
    rates = naming_rate_at_power(limits) if limits else {}
    per_effect: dict[str, list] = {}
    for r in effect_cases:
        per_effect.setdefault(r["hidden"], []).append(bool(r["correct"]))
    return {
        "cases": len(results),
        "top1_accuracy": float(np.mean([r["correct"] for r in effect_cases])) if effect_cases else None,
        "best_candidate_accuracy": float(np.mean([r.get("best_candidate_correct", False) for r in effect_cases])) if effect_cases else None,
        "per_effect_accuracy": {k: float(np.mean(v)) for k, v in per_effect.items()},
        "top1_accuracy_resolvable": float(np.mean([r["correct"] for r in resolvable])) if resolvable else None,
        "resolvable_cases": len(resolvable),
        **{f"median_{key}": median_of(key) for key in ("error_drop", "error_drop_with_observables", "systematic_error_drop",
                                                      "systematic_error_drop_with_observables", "model_error_drop",
                                                      "error_drop_at_hidden_strength")},
        "median_model_error_drop_every_case": float(np.median(every_case)) if added and every_case else None,
        "within_noise_after_add_effect": share_within_noise("error_after"),
        "within_noise_at_hidden_strength": share_within_noise("error_at_hidden_strength"),
        "false_positive_rate": float(np.mean([r["verdict"] != "none" for r in null_cases])) if null_cases else None,
        "top1_accuracy_detectable": float(np.mean([r["correct"] for r in detectable])) if detectable else None,
        "detectable_cases": len(detectable) if traced else None,
        "undetectable": [{key: r[key] for key in ("case", "hidden", "strength", "trace_t", "verdict", "named")}
                         for r in traced if not r["detectable"]],
        "paired_null_false_positive_rate": (float(np.mean([n["verdict"] != "none" for n in paired_nulls]))
                                            if paired_nulls else None),
        "detection_limits": limits,
        "naming_rate_at_power": rates,
        "top1_accuracy_at_power": float(np.mean(list(rates.values()))) if rates else None,
        "outside": [outside_outcome(r, (signatures or {}).get(r["case"])) for r in outside_cases],
    }


def run_selftest(n_per_effect: int = 3, n_null: int = 4, outside: int = 1, seed: int = 0, effects=None, workers: int | None = None,
                 backend: str = "auto", cache_folder: Path | None = None, folder: Path | None = None, progress: bool = True,
                 scene_raw: dict | None = None, model_seeds: int = MODEL_SEEDS, signature_seeds: int = SIGNATURE_SEEDS,
                 replicates: int = REPLICATES,
                 observed: tuple[str, ...] = OBSERVED, extra_signature_seeds: int | None = None, flexure: bool = False,
                 densification: bool = False, add: bool = True, paired: bool = False) -> dict:
    """The whole self-test of draw ``seed`` (its cases, :func:`make_cases`, and its model seeds, :func:`draw_model_scene`);
    returns {"cases": [...], "summary": {...}, "seconds": ...}. ``flexure``: the design also
    bends a beam (:data:`FLEXURE_TEST`); ``densification``: it also compresses to 77 % (:data:`DENSIFICATION_TEST`);
    ``add``: add the named effect (False: the verdicts only, no error drops); ``paired``: diagnose each library
    effect case's specimens without the effect too (:func:`run_case`)."""
    design = benchmark_design(flexure, densification)
    with outside_registered():
        scene = draw_model_scene(model_scene(scene_raw), seed)
        cases = make_cases(n_per_effect, n_null, outside, seed, effects)
        started = time.perf_counter()
        with tempfile.TemporaryDirectory(prefix="aerowarp-selftest-") as tmp:
            base = Path(folder) if folder else Path(tmp)
            cache = RunCache(cache_folder or (Path(tmp) / "cache"))
            with Executor(backend=backend, workers=workers, cache=cache, progress=progress) as executor:
                results = []
                for case in cases:
                    results.append(run_case(case, scene, executor, base, add=add, model_seeds=model_seeds,
                                            signature_seeds=signature_seeds, replicates=replicates,
                                            observed=observed, extra_signature_seeds=extra_signature_seeds, design=design,
                                            paired=paired))
                    if progress:
                        r = results[-1]
                        print(f"case {r['case']}: hidden {r['hidden']}, {r['verdict_text']}, drop {r.get('error_drop')}", file=sys.stderr, flush=True)
                signatures = {case.index: outside_signature(scene, executor, base, hidden_overrides(scene, case.effect, case.strength),
                                                            observed, model_seeds, signature_seeds, replicates, design, seed)
                              for case in cases if case.effect in OUTSIDE_MECHANISMS}
    summary = summarize(results, signatures)
    by_case = {r["case"]: r for r in results}
    for outcome in summary["outside"]:   # each case as the summary judges it, against its signature
        by_case[outcome["case"]]["correct"] = outcome["correct"]
    return {"cases": results, "summary": summary, "seconds": time.perf_counter() - started}
