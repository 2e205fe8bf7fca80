"""Readable and JSON forms of an :class:`~aerowarp.lab.analysis.Analysis`.

The text shows SI values with SI prefixes (MPa, mm) so that they read like the thesis's tables; the JSON
keeps plain SI numbers.
"""

from __future__ import annotations

import dataclasses
import math

from ..jsonable import dumps, jsonable
from .analysis import Analysis
from .consistency import FLAG_THRESHOLD, summary

_PREFIXED = {"Pa": [(1e9, "GPa"), (1e6, "MPa"), (1e3, "kPa"), (1.0, "Pa")],
             "m": [(1.0, "m"), (1e-3, "mm"), (1e-6, "µm"), (1e-9, "nm")],
             "N": [(1e3, "kN"), (1.0, "N")],
             "m²/kg": [(1e3, "m²/g·1e3"), (1.0, "m²/kg")],
             "N·m/kg": [(1e3, "kN·m/kg"), (1.0, "N·m/kg")]}


def format_value(value: float | None, unit: str) -> str:
    """``value`` [unit] with a readable SI prefix, 4 significant digits."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    if unit == "m²/kg":
        return f"{value / 1e3:.4g} m²/g"
    for scale, name in _PREFIXED.get(unit, []):
        if abs(value) >= scale or scale == _PREFIXED[unit][-1][0]:
            return f"{value / scale:.4g} {name}"
    return f"{value:.4g}" if unit in ("1", "") else f"{value:.4g} {unit}"


def _conditions(conditions: dict) -> str:
    parts = []
    if "strain_rate_per_s" in conditions:
        parts.append(f"{conditions['strain_rate_per_s']:g} 1/s")
    if "temperature_c" in conditions:
        parts.append(f"{conditions['temperature_c']:g} °C")
    if "density_kg_m3" in conditions:
        parts.append(f"{conditions['density_kg_m3']:.4g} kg/m³")
    if conditions.get("measured_after_unloading"):
        parts.append("after unloading")
    return ", ".join(parts)


def _table(rows: list[list[str]], header: list[str]) -> list[str]:
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    line = lambda r: "  ".join(str(c).ljust(w) for c, w in zip(r, widths)).rstrip()  # noqa: E731
    return [line(header), line(["-" * w for w in widths]), *(line(r) for r in rows)]


def to_text(analysis: Analysis) -> str:
    """The whole analysis as a readable report, ending with the consistency report."""
    out = [f"aerowarp lab: {analysis.dataset}", f"dataset: {analysis.path}", ""]
    out.append("== Tests: values recomputed from the raw numbers ==")
    for t in analysis.tests:
        head = f"{t.id}  [{t.kind}]  {t.material}"
        cond = _conditions(t.conditions)
        out.append(head + (f"  ({cond})" if cond else ""))
        for v in t.values.values():
            spread = f" ± {format_value(v.std, v.unit)} (n={v.n})" if v.std is not None else ""
            out.append(f"    {v.name:34s} {format_value(v.value, v.unit) + spread:34s} {v.method}")
        for strain, stress in t.stress_at.items():
            out.append(f"    {'stress at strain ' + format(strain, 'g'):34s} {format_value(stress, 'Pa'):34s} "
                       "linear interpolation")
        for c in t.cycles:
            out.append(f"    cycle {c.index}: ε {c.strain_start:.4g} → {c.strain_peak:.4g} → {c.strain_end:.4g}; "
                       f"hysteresis {c.hysteresis_energy_j_m3:.4g} J/m³; recovered {c.recovered_strain:.4g}, "
                       f"permanent {c.permanent_strain:.4g} ({100 * c.recovery_fraction:.3g} % recovered)")
        if t.same_as:
            out.append(f"    stated to behave as {t.same_as}")
        if t.note:
            out.append(f"    note: {t.note}")
        if not t.values and not t.cycles and not t.note and not t.same_as:
            out.append("    (stated values only; nothing to recompute)")
    if analysis.groups:
        out += ["", "== Groups: averages over tests =="]
        for g in analysis.groups:
            out.append(f"{g.id}  ({', '.join(g.tests)})")
            for v in g.values.values():
                spread = f" ± {format_value(v.std, v.unit)}" if v.std is not None else ""
                out.append(f"    {v.name:40s} {format_value(v.value, v.unit) + spread:28s} {v.method}")
    if analysis.relations:
        out += ["", "== Relations across tests =="]
        for r in analysis.relations:
            what = f"{r.y} / between {r.tests[0]} and {r.tests[1]}" if r.law == "ratio" else \
                f"{r.y} against {r.x} ({r.law})"
            out.append(f"{r.id}: {what}")
            for name, fit in r.variants.items():
                out.append(f"    {name:22s} {_fit_text(fit)}")
            if r.note:
                out.append(f"    note: {r.note}")
    out += ["", f"== Consistency report: recomputed against stated (flag: |difference| > {FLAG_THRESHOLD:.0%}) =="]
    rows, sources = [], {}
    for c in analysis.checks:
        rd = c.relative_difference
        flag = "FLAG" if c.flagged else "ok"
        rows.append([c.where, c.quantity, c.statistic, c.basis, format_value(c.recomputed, c.unit),
                     format_value(c.stated, c.unit), f"{100 * rd:+.2f} %" if math.isfinite(rd) else "—",
                     flag + (" (equal at the stated digits)" if c.flagged and c.within_rounding else "")])
        sources.setdefault(c.where, c.source)
    if rows:
        out += _table(rows, ["where", "quantity", "stat", "recomputed from", "recomputed", "stated", "rel. diff",
                             "flag"])
        out += ["", "Stated values are printed in:"]
        out += [f"    {where}: {source}" for where, source in sources.items()]
    else:
        out.append("(the dataset states no values that could be recomputed)")
    s = summary(analysis.checks)
    out += ["", f"{s['checks']} checks; {s['flagged']} differ by more than {FLAG_THRESHOLD:.0%}."]
    return "\n".join(out) + "\n"


def _fit_text(fit: dict) -> str:
    if "error" in fit:
        return fit["error"]
    if "ratio" in fit:
        return f"ratio = {fit['ratio']:.4g}"
    if "exponent" in fit:
        return f"exponent α = {fit['exponent']:.4g} (r² = {fit['r_squared']:.3f}, {fit['n']} points)"
    return f"slope = {fit['slope']:.4g} {fit['slope_unit']} (r² = {fit['r_squared']:.3f}, {fit['n']} points)"


def to_json(analysis: Analysis) -> str:
    """The analysis as JSON (SI numbers; NaN as null), with the checks and their summary."""
    data = jsonable(dataclasses.replace(analysis, checks=[]))
    data["checks"] = [c.as_dict() for c in analysis.checks]
    data["summary"] = summary(analysis.checks)
    return dumps(data, indent=2, ensure_ascii=False) + "\n"
