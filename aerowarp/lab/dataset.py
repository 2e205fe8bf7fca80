"""Measured datasets: a ``dataset.toml`` listing tests, each with its conditions, specimen and data.

A test gives a ``curve`` CSV (``strain,stress_pa`` compression positive, or the raw
``displacement_m,load_n`` with its specimen size and optional ``machine_compliance_m_per_n``), or scalar
``features`` with their replicate spread or replicate values, or both. ``[[group]]`` tables state averages
over several tests (e.g. Table 5's averages); ``[[relation]]`` tables declare a fit across tests (a power
law of strength against density, a trend of the modulus with strain rate or temperature).

Every name ends in its SI unit (:mod:`aerowarp.lab.units`). Every problem raises an
:class:`~aerowarp.errors.InputError` that names the file, the line and the field. The format is documented
in ``aerowarp/lab/README.md``.

Public API: :func:`load_dataset` -> :class:`Dataset` with ``.name``, ``.tests`` (:class:`MeasuredTest`),
``.groups`` (:class:`Group`), ``.relations`` (:class:`Relation`).
"""

from __future__ import annotations

import csv
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from .convert import circle_area, compression_stress_strain
from .flexure import flexure_stress_strain
from .units import unit_of, unit_problem

KINDS = ("compression", "cyclic_compression", "flexure")

RELATION_LAWS = ("power", "linear", "log10", "ratio")

CONDITION_KEYS = {
    "strain_rate_per_s": (float, 0.0, "engineering strain rate [1/s]"),
    "crosshead_speed_m_per_s": (float, 0.0, "crosshead speed [m/s]"),
    "temperature_c": (float, -273.15, "test temperature [°C]"),
    "density_kg_m3": (float, 0.0, "bulk density [kg/m³]"),
    "age_s": (float, None, "time since manufacture [s]"),
    "storage": (str, None, "storage history, free text"),
    "measured_after_unloading": (bool, None, "true: the features were measured after the specimen was loaded to "
                                 "applied_strain and unloaded (BET surface area, thesis Table 4)"),
}
"""Test conditions: name -> (type, exclusive lower bound or None, meaning)."""

SPECIMEN_KEYS = {
    "height_m": "compression specimen height [m]",
    "diameter_m": "compression specimen diameter [m]",
    "area_m2": "compression cross-section [m²] (instead of diameter_m)",
    "width_m": "flexure beam width b [m]",
    "thickness_m": "flexure beam thickness h [m]",
    "span_m": "flexure support span L [m]",
    "poisson_ratio": "Poisson ratio ν [1] (flexure shear correction, Eq. 5)",
    "machine_compliance_m_per_n": "machine compliance [m/N] subtracted from a raw displacement",
}

TEXT_KEYS = ("id", "kind", "material", "source", "note", "same_as", "curve")

ANALYSIS_KEYS = {
    "modulus_max_strain": "upper strain bound [1] of the modulus fit on a curve, or \"auto\" "
                          "(default 0.04 in compression as in the thesis, auto in flexure)",
}

OBSERVABLE_COLUMNS = {
    "lateral_strain": "lateral (radial) strain of the specimen [1], expansion positive (Poisson ratio 0.18, §6.1)",
    "broken_bond_fraction": "cumulative fraction [1] of the interparticle bonds broken (acoustic-emission count over "
                            "its total at failure; Hazzard & Young 2000 compare bond breaks with AE events)",
    "shear_broken_bond_fraction": "cumulative fraction [1] of the interparticle bonds broken in shear (the AE events "
                                  "classed as shear cracks by their RA value and average frequency, Ohno & Ohtsu 2010), "
                                  "on the same scale as broken_bond_fraction",
}
"""Optional columns of a compression curve CSV: observables measured along the same rows, compared by
``aerowarp compare`` with the simulation's columns of the same name."""
FRACTION_COLUMNS = ("broken_bond_fraction", "shear_broken_bond_fraction")
"""The observable columns that count bonds: fractions [1] in [0, 1]."""
CURVE_COLUMNS = ("strain", "stress_pa", "displacement_m", "load_n", "time_s", *OBSERVABLE_COLUMNS)
_COLUMN_STEMS = ("strain", "stress", "displacement", "load", "time", "lateral", "broken", "shear")

FEATURE_TABLE_KEYS = ("mean", "std", "n", "values", "source", "note")


@dataclass(frozen=True)
class Feature:
    """A scalar result in the SI unit of its name's suffix, with its spread and its source.

    ``mean`` and ``std`` (sample, n − 1) are computed from ``values`` when these are given; what the
    source itself states as the average is kept in ``stated_mean`` / ``stated_std`` for checking.
    """

    name: str
    mean: float
    std: float | None = None
    n: int | None = None
    values: tuple[float, ...] | None = None
    source: str = ""
    stated_mean: float | None = None
    stated_std: float | None = None
    note: str = ""

    @property
    def unit(self) -> str:
        return unit_of(self.name) or "?"


@dataclass(frozen=True)
class MeasuredTest:
    """One test of a dataset. ``curve`` is (strain [1], stress [Pa]) compression positive, or None.

    For flexure the curve is (bottom-fibre bending strain, bottom-fibre stress). ``raw`` keeps the
    ``displacement_m`` and ``load_n`` columns when the CSV gave them.
    """

    id: str
    kind: str
    conditions: dict[str, Any]
    specimen: dict[str, float]
    features: dict[str, Feature]
    curve: tuple[np.ndarray, np.ndarray] | None = None
    raw: dict[str, np.ndarray] | None = None
    curve_path: str | None = None
    material: str = ""
    source: str = ""
    note: str = ""
    same_as: str | None = None
    modulus_max_strain: float | None | str = "default"
    line: int = 0
    observables: dict[str, np.ndarray] = field(default_factory=dict)   # OBSERVABLE_COLUMNS along the curve's rows

    @property
    def area_m2(self) -> float | None:
        """Compression cross-section [m²]: ``area_m2``, else π d²/4 from ``diameter_m``."""
        if "area_m2" in self.specimen:
            return self.specimen["area_m2"]
        if "diameter_m" in self.specimen:
            return circle_area(self.specimen["diameter_m"])
        return None


@dataclass(frozen=True)
class Group:
    """Averages a source states over several tests (``tests``), e.g. the 'Average' rows of Table 5."""

    id: str
    tests: tuple[str, ...]
    features: dict[str, Feature]
    source: str = ""
    note: str = ""


@dataclass(frozen=True)
class Relation:
    """A fit across tests: ``y`` (a feature) against ``x`` (a condition or feature).

    ``law``: ``power`` (y = A x^α, the exponent α), ``linear`` (slope per unit of x), ``log10``
    (slope per decade of x) or ``ratio`` (y of the first test over y of the second; no x).
    ``stated_exponent`` / ``stated_slope`` / ``stated_ratio`` are what the source states.
    """

    id: str
    y: str
    x: str | None
    tests: tuple[str, ...]
    law: str = "power"
    stated_exponent: float | None = None
    stated_slope: float | None = None
    stated_ratio: float | None = None
    source: str = ""
    note: str = ""


@dataclass(frozen=True)
class Dataset:
    """A measured dataset (see the module docstring)."""

    name: str
    path: Path
    tests: list[MeasuredTest]
    groups: list[Group] = field(default_factory=list)
    relations: list[Relation] = field(default_factory=list)
    material: str = ""
    description: str = ""
    source: str = ""

    def test(self, test_id: str) -> MeasuredTest:
        """The test with this id (KeyError if absent)."""
        for t in self.tests:
            if t.id == test_id:
                return t
        raise KeyError(test_id)


# ----------------------------------------------------------------------------------------------------
# Line numbers for TOML fields (tomllib gives none).


class _Lines:
    """Finds the line of ``[[section]]`` number k, and of a key inside it, in a TOML text."""

    _HEADER = re.compile(r"^\s*\[\[\s*([A-Za-z0-9_.]+)\s*\]\]")
    _SUBTABLE = re.compile(r"^\s*\[\s*([A-Za-z0-9_.]+)\s*\]")

    def __init__(self, text: str):
        self.lines = text.splitlines()
        self.blocks: dict[str, list[tuple[int, int]]] = {}
        current, start = None, 0
        for number, line in enumerate(self.lines, start=1):
            match = self._HEADER.match(line) or self._SUBTABLE.match(line)
            if match is None:
                continue
            name = match.group(1)
            if current is not None and name.startswith(f"{current}."):
                continue  # [test.features] and the like belong to the current [[test]]
            if current is not None:
                self.blocks.setdefault(current, []).append((start, number - 1))
            current, start = (name, number) if self._HEADER.match(line) else (None, number)
        if current is not None:
            self.blocks.setdefault(current, []).append((start, len(self.lines)))

    def of(self, section: str | None, index: int = 0, key: str | None = None) -> int:
        """1-based line of ``key`` in the index-th ``[[section]]`` (its header line if key not found)."""
        if section is None:
            first, last = 1, len(self.lines)
        else:
            spans = self.blocks.get(section, [])
            if index >= len(spans):
                return 0
            first, last = spans[index]
        if key is not None:
            pattern = re.compile(rf"(^|[\s{{,.]){re.escape(key)}\s*=")
            for number in range(first, last + 1):
                if pattern.search(self.lines[number - 1]):
                    return number
        return first


class _Where:
    """Builds located errors: ``path:line`` as the source and ``section[id].key`` as the field."""

    def __init__(self, path: Path, lines: _Lines, section: str | None, index: int, label: str):
        self.path, self.lines, self.section, self.index, self.label = path, lines, section, index, label

    def error(self, key: str | None, problem: str, fix: str, search: str | None = None) -> InputError:
        line = self.lines.of(self.section, self.index, search or (key.split(".")[-1] if key else None))
        name = f"{self.label}.{key}" if key else self.label
        return InputError(f"{self.path}:{line}", name, problem, fix)


# ----------------------------------------------------------------------------------------------------
# Values


def _number(value: Any, where: _Where, key: str, lower: float | None = None, search: str | None = None) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise where.error(key, f"expected a number, got {value!r}", "write a plain number in SI units", search)
    value = float(value)
    if not math.isfinite(value):
        raise where.error(key, f"is {value}", "write a finite number", search)
    if lower is not None and value <= lower:
        raise where.error(key, f"{value!r} must be > {lower}", f"give a value above {lower}", search)
    return value


def _flag(value: Any, where: _Where, key: str) -> bool:
    if not isinstance(value, bool):
        raise where.error(key, f"expected true or false, got {value!r}", f"write {key} = true (or false)")
    return value


def _text(value: Any, where: _Where, key: str) -> str:
    if not isinstance(value, str):
        raise where.error(key, f"expected a string, got {value!r}", f'write {key} = "..."')
    return value


def _check_name(name: str, where: _Where, key: str) -> None:
    problem = unit_problem(name)
    if problem is not None:
        raise where.error(key, problem[0], problem[1])


def _feature(name: str, value: Any, where: _Where, default_source: str) -> Feature:
    key = f"features.{name}"
    _check_name(name, where, key)
    if isinstance(value, (list, tuple)):
        value = {"values": value}
    if not isinstance(value, dict):
        value = {"mean": value}
    unknown = sorted(set(value) - set(FEATURE_TABLE_KEYS))
    if unknown:
        raise where.error(f"{key}.{unknown[0]}", "is not a feature field",
                          f"use only {', '.join(FEATURE_TABLE_KEYS)}", search=name)
    source = _text(value.get("source", default_source), where, f"{key}.source")
    note = _text(value.get("note", ""), where, f"{key}.note")
    stated_mean = (None if "mean" not in value
                   else _number(value["mean"], where, f"{key}.mean", search=name))
    stated_std = None
    if "std" in value:
        stated_std = _number(value["std"], where, f"{key}.std", search=name)
        if stated_std < 0:
            raise where.error(f"{key}.std", "is negative", "give the standard deviation as a positive number",
                              search=name)
    n = value.get("n")
    if n is not None and (isinstance(n, bool) or not isinstance(n, int) or n < 1):
        raise where.error(f"{key}.n", f"expected a whole number >= 1, got {n!r}", "write the replicate count",
                          search=name)
    values = value.get("values")
    if values is not None:
        if not isinstance(values, (list, tuple)) or len(values) == 0:
            raise where.error(f"{key}.values", f"expected a non-empty list of numbers, got {values!r}",
                              "write values = [v1, v2, ...]", search=name)
        values = tuple(_number(v, where, f"{key}.values", search=name) for v in values)
        if n is not None and n != len(values):
            raise where.error(f"{key}.n", f"says {n} but {len(values)} values are given",
                              "make n match the values, or drop n", search=name)
        array = np.asarray(values)
        std = float(np.std(array, ddof=1)) if array.size > 1 else None
        return Feature(name, float(array.mean()), std, len(values), values, source, stated_mean, stated_std, note)
    if stated_mean is None:
        raise where.error(key, "gives neither a value, a mean nor values",
                          f"write {name} = 1.0, {name} = [..], or {name} = {{ mean = .., std = .. }}", search=name)
    return Feature(name, stated_mean, stated_std, n, None, source, stated_mean, stated_std, note)


def _features(table: Any, where: _Where, default_source: str) -> dict[str, Feature]:
    if table is None:
        return {}
    if not isinstance(table, dict):
        raise where.error("features", f"expected a table, got {table!r}", "write features = { name_unit = value }")
    return {name: _feature(name, value, where, default_source) for name, value in table.items()}


def _unknown_key(key: str, known: list[str], where: _Where) -> InputError:
    problem = unit_problem(key)
    if problem is not None and problem[0] != "has no recognised unit suffix":
        return where.error(key, problem[0], problem[1])
    return where.error(key, "is not a known field", f"remove it, or use one of: {', '.join(sorted(known))}")


# ----------------------------------------------------------------------------------------------------
# Curves


def _read_csv(path: Path, kind: str, where: _Where) -> dict[str, np.ndarray]:
    """Columns of a curve CSV. Lines starting with '#' are comments. Errors name the CSV's line."""
    if not path.is_file():
        raise where.error("curve", f"file {path} not found", "give the CSV's path relative to the dataset.toml")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(str(path), None, f"cannot be read ({error})", "save it as UTF-8 text") from error
    rows = [(number, line) for number, line in enumerate(text.splitlines(), start=1)
            if line.strip() and not line.lstrip().startswith("#")]
    if not rows:
        raise InputError(f"{path}:1", None, "is empty (no header, no data)",
                         "write a header 'strain,stress_pa' or 'displacement_m,load_n' and the data rows")
    header_line, header_text = rows[0]
    header = [name.strip() for name in next(csv.reader([header_text]))]
    for name in header:
        if name in CURVE_COLUMNS:
            continue
        stem = next((s for s in _COLUMN_STEMS if name.startswith(s)), None)
        problem = unit_problem(name) if stem else None
        if problem and problem[0] != "has no recognised unit suffix":
            raise InputError(f"{path}:{header_line}", name, problem[0], problem[1])
        raise InputError(f"{path}:{header_line}", name, "is not a known column",
                         f"use the columns {', '.join(CURVE_COLUMNS)}")
    if len(set(header)) != len(header):
        raise InputError(f"{path}:{header_line}", None, "repeats a column name", "give each column once")
    pairs = [pair for pair in (("strain", "stress_pa"), ("displacement_m", "load_n")) if set(pair) <= set(header)]
    if len(pairs) != 1:
        missing = ("a complete pair of columns" if not pairs else "only one pair of columns")
        raise InputError(f"{path}:{header_line}", "header",
                         f"needs {missing}: strain,stress_pa or displacement_m,load_n (found {','.join(header)})",
                         "give exactly one of the two pairs")
    data = {name: [] for name in header}
    for number, line in rows[1:]:
        cells = next(csv.reader([line]))
        if len(cells) != len(header):
            raise InputError(f"{path}:{number}", None, f"has {len(cells)} values but the header has {len(header)}",
                             "give one value per column")
        for name, cell in zip(header, cells):
            try:
                value = float(cell)
            except ValueError:
                raise InputError(f"{path}:{number}", name, f"{cell.strip()!r} is not a number",
                                 "write a plain number in SI units") from None
            if not math.isfinite(value):
                raise InputError(f"{path}:{number}", name, f"is {cell.strip()}", "remove or repair this row")
            data[name].append(value)
    if len(rows) < 3:
        raise InputError(f"{path}:{header_line}", None, f"has {len(rows) - 1} data rows", "give at least 2 data rows")
    columns = {name: np.asarray(values) for name, values in data.items()}
    x_name, y_name = pairs[0]
    if kind != "cyclic_compression":
        steps = np.diff(columns[x_name])
        if np.any(steps < 0):
            bad = int(np.nonzero(steps < 0)[0][0]) + 1
            raise InputError(f"{path}:{rows[bad + 1][0]}", x_name,
                             f"decreases ({float(columns[x_name][bad - 1])!r} -> {float(columns[x_name][bad])!r}) in a monotonic "
                             f"{kind} test", "sort the rows, trim the unloading, or declare kind = \"cyclic_compression\"")
    if not np.any(columns[y_name] > 0):
        raise InputError(f"{path}:{header_line}", y_name, "has no positive value",
                         "give compression (and, in flexure, the load) as positive numbers")
    return columns


def _observables(columns: dict[str, np.ndarray], kind: str, path: Path) -> dict[str, np.ndarray]:
    """The curve's optional observable columns (compression kinds only); a bond fraction must lie in [0, 1]."""
    found = {name: columns[name] for name in OBSERVABLE_COLUMNS if name in columns}
    if found and kind not in ("compression", "cyclic_compression"):
        raise InputError(str(path), next(iter(found)), f"is an observable of compression curves, not of a {kind} test",
                         "remove the column, or declare the test's kind as compression")
    for name in FRACTION_COLUMNS:
        fraction = found.get(name)
        if fraction is not None and (fraction.min() < 0.0 or fraction.max() > 1.0):
            raise InputError(str(path), name, f"leaves [0, 1] (from {fraction.min():g} to {fraction.max():g})",
                             "give the cumulative fraction of bonds broken, between 0 and 1")
    return found


def _curve(columns: dict[str, np.ndarray], kind: str, specimen: dict[str, float], where: _Where):
    if "strain" in columns:
        return columns["strain"], columns["stress_pa"], None
    raw = {"displacement_m": columns["displacement_m"], "load_n": columns["load_n"]}
    compliance = specimen.get("machine_compliance_m_per_n", 0.0)
    if kind == "flexure":
        for key in ("width_m", "thickness_m", "span_m", "poisson_ratio"):
            if key not in specimen:
                raise where.error(key, "is required to convert a displacement_m,load_n flexure curve",
                                  f"add {key} = ... ({SPECIMEN_KEYS[key]})", search="curve")
        strain, stress = flexure_stress_strain(raw["displacement_m"], raw["load_n"], specimen["span_m"],
                                               specimen["width_m"], specimen["thickness_m"],
                                               specimen["poisson_ratio"], compliance)
    else:
        if "height_m" not in specimen:
            raise where.error("height_m", "is required to convert a displacement_m,load_n curve",
                              "add height_m = ... (the specimen's original height [m])", search="curve")
        if "area_m2" in specimen:
            area = specimen["area_m2"]
        elif "diameter_m" in specimen:
            area = circle_area(specimen["diameter_m"])
        else:
            raise where.error("diameter_m", "is required (or area_m2) to convert a displacement_m,load_n curve",
                              "add diameter_m = ... or area_m2 = ...", search="curve")
        strain, stress = compression_stress_strain(raw["displacement_m"], raw["load_n"], specimen["height_m"],
                                                   area, compliance)
    return strain, stress, raw


# ----------------------------------------------------------------------------------------------------
# Tables


def _test(table: Any, index: int, folder: Path, where: _Where, default_source: str,
          default_material: str) -> MeasuredTest:
    if not isinstance(table, dict):
        raise where.error(None, "is not a table", "write [[test]] followed by key = value lines")
    known = [*TEXT_KEYS, *CONDITION_KEYS, *SPECIMEN_KEYS, *ANALYSIS_KEYS, "features"]
    for key in table:
        if key not in known:
            raise _unknown_key(key, known, where)
    for key in ("id", "kind"):
        if key not in table:
            raise where.error(key, "is required", f'add {key} = "..."')
    text = {key: _text(table[key], where, key) for key in TEXT_KEYS if key in table}
    where.label = f"test[{text['id']}]"
    if text["kind"] not in KINDS:
        raise where.error("kind", f"{text['kind']!r} is not a test kind", f"use one of {', '.join(KINDS)}")
    conditions: dict[str, Any] = {}
    for key, (kind_of, lower, _) in CONDITION_KEYS.items():
        if key in table:
            conditions[key] = (_text(table[key], where, key) if kind_of is str else
                               _flag(table[key], where, key) if kind_of is bool else _number(table[key], where, key, lower))
    specimen: dict[str, float] = {}
    for key in SPECIMEN_KEYS:
        if key in table:
            lower = -1.0 if key == "poisson_ratio" else (None if key == "machine_compliance_m_per_n" else 0.0)
            specimen[key] = _number(table[key], where, key, lower)
    if specimen.get("machine_compliance_m_per_n", 0.0) < 0:
        raise where.error("machine_compliance_m_per_n", "is negative", "give the compliance as a number >= 0 m/N")
    if "poisson_ratio" in specimen and specimen["poisson_ratio"] > 0.5:
        raise where.error("poisson_ratio", f"{specimen['poisson_ratio']} exceeds 0.5", "give a value in (-1, 0.5]")
    bound: float | None | str = "default"
    if "modulus_max_strain" in table:
        value = table["modulus_max_strain"]
        if value == "auto":
            bound = None
        else:
            bound = _number(value, where, "modulus_max_strain", 0.0)
    source = text.get("source", default_source)
    features = _features(table.get("features"), where, source)
    if "density_kg_m3" not in conditions and "density_kg_m3" in features:
        conditions["density_kg_m3"] = features["density_kg_m3"].mean
    curve = raw = curve_path = None
    observables: dict[str, np.ndarray] = {}
    if "curve" in text:
        csv_path = (folder / text["curve"]).resolve()
        columns = _read_csv(csv_path, text["kind"], where)
        strain, stress, raw = _curve(columns, text["kind"], specimen, where)
        curve, curve_path = (strain, stress), str(csv_path)
        observables = _observables(columns, text["kind"], csv_path)
    if curve is None and not features and "note" not in text and "same_as" not in text:
        raise where.error("features", "the test gives no data", 'add curve = "file.csv", features = {...}, '
                          'or at least a note = "..." with what the source says')
    return MeasuredTest(text["id"], text["kind"], conditions, specimen, features, curve, raw, curve_path,
                        text.get("material", default_material), source, text.get("note", ""), text.get("same_as"),
                        bound, where.lines.of("test", index), observables)


def _ids(value: Any, where: _Where, key: str, known: set[str]) -> tuple[str, ...]:
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        raise where.error(key, f"expected a non-empty list of test ids, got {value!r}", f'write {key} = ["id1", "id2"]')
    for v in value:
        if v not in known:
            raise where.error(key, f"names the unknown test {v!r}", "use the id of a [[test]] of this dataset")
    return tuple(value)


def _group(table: Any, where: _Where, known: set[str], default_source: str) -> Group:
    if not isinstance(table, dict):
        raise where.error(None, "is not a table", "write [[group]] followed by key = value lines")
    allowed = ["id", "tests", "features", "source", "note"]
    for key in table:
        if key not in allowed:
            raise _unknown_key(key, allowed, where)
    if "id" not in table:
        raise where.error("id", "is required", 'add id = "..."')
    where.label = f"group[{_text(table['id'], where, 'id')}]"
    if "tests" not in table:
        raise where.error("tests", "is required", 'add tests = ["id1", "id2"]')
    source = _text(table.get("source", default_source), where, "source")
    return Group(table["id"], _ids(table["tests"], where, "tests", known),
                 _features(table.get("features"), where, source), source, _text(table.get("note", ""), where, "note"))


def _relation(table: Any, where: _Where, known: set[str], default_source: str) -> Relation:
    if not isinstance(table, dict):
        raise where.error(None, "is not a table", "write [[relation]] followed by key = value lines")
    allowed = ["id", "y", "x", "tests", "law", "stated_exponent", "stated_slope", "stated_ratio", "source", "note"]
    for key in table:
        if key not in allowed:
            raise _unknown_key(key, allowed, where)
    for key in ("id", "y", "tests"):
        if key not in table:
            raise where.error(key, "is required", f"add {key} = ...")
    where.label = f"relation[{_text(table['id'], where, 'id')}]"
    law = _text(table.get("law", "power"), where, "law")
    if law not in RELATION_LAWS:
        raise where.error("law", f"{law!r} is not a law", f"use one of {', '.join(RELATION_LAWS)}")
    if law != "ratio" and "x" not in table:
        raise where.error("x", "is required", "add x = \"density_kg_m3\" (a condition or feature name)")
    for key in ("y", "x"):
        if key in table:
            _check_name(_text(table[key], where, key), where, key)
    tests = _ids(table["tests"], where, "tests", known)
    if law == "ratio" and len(tests) != 2:
        raise where.error("tests", f"a ratio needs exactly 2 tests, got {len(tests)}", 'write tests = ["a", "b"] for a/b')
    stated = {key: _number(table[key], where, key)
              for key in ("stated_exponent", "stated_slope", "stated_ratio") if key in table}
    return Relation(table["id"], table["y"], table.get("x"), tests, law,
                    stated.get("stated_exponent"), stated.get("stated_slope"), stated.get("stated_ratio"),
                    _text(table.get("source", default_source), where, "source"),
                    _text(table.get("note", ""), where, "note"))


def load_dataset(path) -> Dataset:
    """Read and validate a ``dataset.toml`` and its curve CSVs. Raises InputError (file, line, field)."""
    path = Path(path)
    if not path.is_file():
        raise InputError(str(path), None, "file not found", "give the path of a dataset.toml")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(str(path), None, f"cannot be read ({error})", "save it as UTF-8 text") from error
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        line = re.search(r"line (\d+)", str(error))
        where = f"{path}:{line.group(1)}" if line else str(path)
        raise InputError(where, None, f"is not valid TOML ({error})", "fix the syntax at that line") from None
    lines = _Lines(text)
    top = _Where(path, lines, None, 0, "dataset")
    allowed = ["name", "material", "description", "source", "test", "group", "relation"]
    for key in document:
        if key not in allowed:
            raise _unknown_key(key, allowed, top)
    if "name" not in document:
        raise top.error("name", "is required", 'add name = "..." at the top of the file')
    name = _text(document["name"], top, "name")
    material = _text(document.get("material", ""), top, "material")
    description = _text(document.get("description", ""), top, "description")
    source = _text(document.get("source", ""), top, "source")
    raw_tests = document.get("test")
    if not isinstance(raw_tests, list) or not raw_tests:
        raise top.error("test", "the dataset lists no tests", "add at least one [[test]] table")
    tests = []
    for index, table in enumerate(raw_tests):
        tests.append(_test(table, index, path.parent, _Where(path, lines, "test", index, f"test[{index}]"), source,
                           material))
    ids = [t.id for t in tests]
    for index, test_id in enumerate(ids):
        if ids.index(test_id) != index:
            raise _Where(path, lines, "test", index, f"test[{test_id}]").error("id", "repeats an earlier test's id",
                                                                               "give each test its own id")
    known = set(ids)
    for index, t in enumerate(tests):
        if t.same_as is not None and t.same_as not in known:
            raise _Where(path, lines, "test", index, f"test[{t.id}]").error(
                "same_as", f"names the unknown test {t.same_as!r}", "use the id of another [[test]]")
    groups = [_group(table, _Where(path, lines, "group", index, f"group[{index}]"), known, source)
              for index, table in enumerate(_list(document.get("group"), top, "group"))]
    relations = [_relation(table, _Where(path, lines, "relation", index, f"relation[{index}]"), known, source)
                 for index, table in enumerate(_list(document.get("relation"), top, "relation"))]
    return Dataset(name, path, tests, groups, relations, material, description, source)


def _list(value: Any, where: _Where, key: str) -> list:
    if value is None:
        return []
    if not isinstance(value, list):
        raise where.error(key, "must be an array of tables", f"write [[{key}]] headers")
    return value
