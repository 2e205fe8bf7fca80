"""Analysis of a measured dataset: what the thesis computes, recomputed from the raw numbers.

Per test: modulus, strength and failure strain from a curve (compression, §6.1), flexural modulus by
Eq. 5 and strength σ = M c / I (flexure, §6.2, Appendix A), cycles (cyclic), replicate statistics,
specific strength (Table 3). Per group: the averages over several tests. Per relation: power-law
exponents (σ ∝ ρ^α, §6.1), ratios, trends with strain rate and temperature. Every recomputed value
that its source also states becomes a :class:`~aerowarp.lab.consistency.Check`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import compression, cyclic, flexure, statistics
from .consistency import Check
from .dataset import Dataset, MeasuredTest, Relation
from .units import unit_of


@dataclass(frozen=True)
class Value:
    """A recomputed quantity in SI (``unit``). ``origin``: 'replicates' (statistics of stated values) or
    'derived' (computed from raw numbers or a curve)."""

    name: str
    value: float
    unit: str
    method: str
    origin: str = "derived"
    std: float | None = None
    n: int | None = None


@dataclass
class TestAnalysis:
    id: str
    kind: str
    material: str
    conditions: dict
    values: dict[str, Value] = field(default_factory=dict)
    stress_at: dict[float, float] = field(default_factory=dict)   # strain [1] -> stress [Pa]
    cycles: list[cyclic.Cycle] = field(default_factory=list)
    note: str = ""
    same_as: str | None = None


@dataclass
class GroupAnalysis:
    id: str
    tests: tuple[str, ...]
    values: dict[str, Value] = field(default_factory=dict)


@dataclass
class RelationAnalysis:
    id: str
    law: str
    y: str
    x: str | None
    tests: tuple[str, ...]
    variants: dict[str, dict] = field(default_factory=dict)  # variant name -> fit result
    note: str = ""


@dataclass
class Analysis:
    dataset: str
    path: str
    tests: list[TestAnalysis]
    groups: list[GroupAnalysis]
    relations: list[RelationAnalysis]
    checks: list[Check]


def _put(result: TestAnalysis, name: str, value: float, method: str, origin: str = "derived",
         std: float | None = None, n: int | None = None) -> None:
    result.values[name] = Value(name, float(value), unit_of(name) or "?", method, origin, std, n)


def _curve_values(test: MeasuredTest, result: TestAnalysis, stress_at_strains) -> None:
    strain, stress = test.curve
    bound = test.modulus_max_strain
    if test.kind == "flexure":
        bound = None if bound == "default" else bound
        fit = compression.initial_modulus_fit(strain, stress, bound)
        span = "auto-detected linear part" if bound is None else f"strain ≤ {bound:g}"
        _put(result, "flexural_modulus_pa", fit.modulus_pa,
             f"slope of bending σ–ε ({span}, to ε = {fit.strain_max:.4g}); = Eq. 5 with P/Δ the slope")
        _put(result, "flexural_strength_pa", flexure.flexural_strength(stress), "max σ = M c / I at mid-span")
        _put(result, "failure_strain", compression.failure_strain(strain, stress),
             "bottom-fibre bending strain at the maximum load")
        if test.raw is not None:
            peak = int(np.argmax(test.raw["load_n"]))
            _put(result, "failure_load_n", test.raw["load_n"][peak], "maximum load of the record")
            _put(result, "failure_displacement_m", test.raw["displacement_m"][peak],
                 "crosshead displacement at the maximum load")
        return
    bound = compression.THESIS_LINEAR_BOUND if bound == "default" else bound
    if test.kind == "cyclic_compression":
        result.cycles = cyclic.cycles(strain, stress)
        turns = cyclic.turning_points(strain)
        first = slice(0, int(turns[1]) + 1 if turns.size > 1 else strain.size)
        load_strain, load_stress = strain[first], stress[first]
    else:
        load_strain, load_stress = strain, stress
    fit = compression.initial_modulus_fit(load_strain, load_stress, bound)
    text = "auto-detected linear part" if bound is None else f"strain ≤ {bound:g}"
    _put(result, "modulus_pa", fit.modulus_pa, f"least-squares slope, {text} (thesis §6.1: < 4 %)")
    auto = compression.initial_modulus_fit(load_strain, load_stress, None)
    _put(result, "modulus_auto_pa", auto.modulus_pa,
         f"least-squares slope of the auto-detected linear part (to ε = {auto.strain_max:.4g})")
    _put(result, "linear_region_end_strain", auto.strain_max, "end of the auto-detected linear part")
    peak_stress, peak_strain = compression.strength(strain, stress)
    _put(result, "strength_pa", peak_stress, "maximum stress")
    _put(result, "failure_strain", peak_strain, "strain at the maximum stress")
    if stress_at_strains:
        values = compression.stress_at(strain, stress, stress_at_strains)
        result.stress_at = {float(e): float(s) for e, s in zip(stress_at_strains, values)}


def _flexure_from_scalars(test: MeasuredTest, result: TestAnalysis) -> None:
    needed = ("width_m", "thickness_m", "span_m", "poisson_ratio")
    f = test.features
    if not all(k in test.specimen for k in needed) or "failure_load_n" not in f:
        return
    b, h, span, nu = (test.specimen[k] for k in needed)
    load = f["failure_load_n"].mean
    _put(result, "flexural_strength_pa", flexure.flexural_stress(load, span, b, h),
         "σ = M c / I = 3 P L / (2 b h²), P = failure load")
    if "failure_displacement_m" in f:
        delta = f["failure_displacement_m"].mean
        _put(result, "flexural_modulus_pa", flexure.flexural_modulus_eq5(load, delta, span, b, h, nu),
             "Eq. 5, secant at failure (P, Δ at failure), k = 48/5 as Appendix A")
        _put(result, "flexural_modulus_timoshenko_pa",
             flexure.flexural_modulus_eq5(load, delta, span, b, h, nu, flexure.TIMOSHENKO_SHEAR_COEFFICIENT),
             "Eq. 5 form with the textbook shear coefficient k = 12/5 (for comparison)")
        _put(result, "failure_strain", flexure.bending_strain(delta, span, h, nu),
             "bottom-fibre bending strain at failure, 6 h Δ_b / L²")


def analyse_test(test: MeasuredTest, stress_at_strains=()) -> TestAnalysis:
    """Recompute what can be recomputed for one test (see the module docstring)."""
    result = TestAnalysis(test.id, test.kind, test.material, dict(test.conditions), note=test.note,
                          same_as=test.same_as)
    for name, feature in test.features.items():
        if feature.values is not None and len(feature.values) > 1:
            _put(result, name, feature.mean, f"mean and sample std of {feature.n} replicate values",
                 "replicates", feature.std, feature.n)
    if test.curve is not None:
        _curve_values(test, result, stress_at_strains)
    elif test.kind == "flexure":
        _flexure_from_scalars(test, result)
    strength = result.values.get("strength_pa")
    strength_value = strength.value if strength is not None else (
        test.features["strength_pa"].mean if "strength_pa" in test.features else None)
    density = test.conditions.get("density_kg_m3")
    if strength_value is not None and density is not None:
        _put(result, "specific_strength_n_m_per_kg", statistics.specific_strength(strength_value, density),
             "strength / density (Table 3)")
    return result


def _test_checks(test: MeasuredTest, result: TestAnalysis) -> list[Check]:
    checks = []
    for name, value in result.values.items():
        feature = test.features.get(name)
        if feature is None:
            continue
        if value.origin == "replicates":
            if feature.stated_mean is not None:
                checks.append(Check(test.id, name, "mean", value.value, feature.stated_mean, value.unit,
                                    value.method, feature.source, f"{value.n} replicates"))
            if feature.stated_std is not None and value.std is not None:
                checks.append(Check(test.id, name, "std", value.std, feature.stated_std, value.unit,
                                    value.method, feature.source, f"{value.n} replicates"))
        elif feature.stated_mean is not None:
            checks.append(Check(test.id, name, "value", value.value, feature.stated_mean, value.unit,
                                value.method, feature.source, "curve" if test.curve is not None else "raw numbers"))
    return checks


def _group(dataset: Dataset, group, results: dict[str, TestAnalysis]) -> tuple[GroupAnalysis, list[Check]]:
    out = GroupAnalysis(group.id, group.tests)
    checks = []
    for name, stated in group.features.items():
        members = [dataset.test(t) for t in group.tests]
        pools = {}
        stated_values, complete = [], True
        for t in members:
            if name in t.features:
                stated_values.extend(t.features[name].values or (t.features[name].mean,))
            elif name in t.conditions:
                stated_values.append(float(t.conditions[name]))
            else:
                complete = False
        if complete and stated_values:
            pools["stated"] = (stated_values, "members' stated values")
        basis = {"stated": "members as stated", "recomputed": "members recomputed"}
        derived = [results[t.id].values[name] for t in members
                   if name in results[t.id].values and results[t.id].values[name].origin == "derived"]
        if derived and len(derived) == len(members):
            pools["recomputed"] = ([v.value for v in derived], f"members' values by: {derived[0].method}")
        for key, (values, how) in pools.items():
            stats = statistics.replicate_stats(values)
            std = stats.std if stats.n > 1 else None
            label = f"{name} ({key})"
            method = f"mean of {stats.n} {how}"
            out.values[label] = Value(label, stats.mean, unit_of(name) or "?", method,
                                      "replicates" if key == "stated" else "derived", std, stats.n)
            if stated.stated_mean is not None:
                checks.append(Check(group.id, name, "mean", stats.mean, stated.stated_mean, unit_of(name) or "?",
                                    method, stated.source, basis[key]))
            if stated.stated_std is not None and std is not None:
                checks.append(Check(group.id, name, "std", std, stated.stated_std, unit_of(name) or "?",
                                    method.replace("mean", "sample std", 1), stated.source, basis[key]))
    return out, checks


def _lookup(test: MeasuredTest, result: TestAnalysis, name: str, stated: bool = False):
    """(mean, replicate values or None) of a feature or condition of a test; None if absent."""
    if name in test.features:
        f = test.features[name]
        mean = f.stated_mean if stated and f.stated_mean is not None else f.mean
        return mean, f.values
    if name in result.values:
        return result.values[name].value, None
    if name in test.conditions:
        return float(test.conditions[name]), None
    return None


def _relation(dataset: Dataset, rel: Relation, results: dict[str, TestAnalysis]):
    out = RelationAnalysis(rel.id, rel.law, rel.y, rel.x, rel.tests, note=rel.note)
    checks = []
    tests = [dataset.test(t) for t in rel.tests]
    variants = {"test means": False}
    if any(name in t.features and t.features[name].values is not None and t.features[name].stated_mean is not None
           for t in tests for name in (rel.y, rel.x)):
        variants["stated averages"] = True
    for variant, use_stated in variants.items():
        ys = [_lookup(t, results[t.id], rel.y, use_stated) for t in tests]
        if any(v is None for v in ys):
            out.variants[variant] = {"error": f"a test lacks {rel.y}"}
            continue
        if rel.law == "ratio":
            ratio = ys[0][0] / ys[1][0]
            out.variants[variant] = {"ratio": ratio, "points": {t.id: y[0] for t, y in zip(tests, ys)}}
            if rel.stated_ratio is not None:
                checks.append(Check(rel.id, rel.y, "ratio", ratio, rel.stated_ratio, "1",
                                    f"{rel.tests[0]} / {rel.tests[1]}, {variant}", rel.source, variant))
            continue
        xs = [_lookup(t, results[t.id], rel.x, use_stated) for t in tests]
        if any(v is None for v in xs):
            out.variants[variant] = {"error": f"a test lacks {rel.x}"}
            continue
        x, y = [v[0] for v in xs], [v[0] for v in ys]
        out.variants[variant] = _fit(rel, x, y, checks, variant)
        if variant == "test means" and all(v[1] is not None for v in xs + ys) and \
                all(len(a[1]) == len(b[1]) for a, b in zip(xs, ys)):
            x = [v for a in xs for v in a[1]]
            y = [v for a in ys for v in a[1]]
            out.variants["individual specimens"] = _fit(rel, x, y, checks, "individual specimens")
    return out, checks


def _fit(rel: Relation, x, y, checks: list[Check], variant: str) -> dict:
    points = {"x": list(map(float, x)), "y": list(map(float, y))}
    if rel.law == "power":
        fit = statistics.power_law_fit(x, y)
        if rel.stated_exponent is not None:
            checks.append(Check(rel.id, f"{rel.y} ∝ {rel.x}^α", "exponent", fit.exponent, rel.stated_exponent,
                                "1", f"log-log least squares over {fit.n} points, {variant}", rel.source, variant))
        return {"exponent": fit.exponent, "prefactor": fit.prefactor, "r_squared": fit.r_squared, "n": fit.n,
                **points}
    fit = statistics.linear_trend(x, y, log10_x=rel.law == "log10")
    if rel.stated_slope is not None:
        checks.append(Check(rel.id, f"d {rel.y} / d {rel.x}", "slope", fit.slope, rel.stated_slope,
                            _slope_unit(rel), f"least squares over {fit.n} points, {variant}", rel.source,
                            variant))
    return {"slope": fit.slope, "slope_unit": _slope_unit(rel), "intercept": fit.intercept,
            "r_squared": fit.r_squared, "n": fit.n, **points}


def _slope_unit(rel: Relation) -> str:
    y_unit = unit_of(rel.y) or "?"
    return f"{y_unit} per decade" if rel.law == "log10" else f"{y_unit}/{unit_of(rel.x) or '?'}"


def analyse_dataset(dataset: Dataset, stress_at_strains=()) -> Analysis:
    """Analyse every test, group and relation of ``dataset`` and collect the consistency checks."""
    results = {t.id: analyse_test(t, stress_at_strains) for t in dataset.tests}
    checks = [c for t in dataset.tests for c in _test_checks(t, results[t.id])]
    groups = []
    for group in dataset.groups:
        analysis, group_checks = _group(dataset, group, results)
        groups.append(analysis)
        checks.extend(group_checks)
    relations = []
    for rel in dataset.relations:
        analysis, rel_checks = _relation(dataset, rel, results)
        relations.append(analysis)
        checks.extend(rel_checks)
    return Analysis(dataset.name, str(dataset.path), list(results.values()), groups, relations, checks)
