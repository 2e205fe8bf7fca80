"""The unit-suffix convention of measured datasets: every quantity's name ends in its SI unit.

``modulus_pa`` is in Pa, ``height_m`` in m, ``density_kg_m3`` in kg/m³, ``failure_load_n`` in N,
``temperature_c`` in °C. Strains, ratios and fractions are dimensionless and carry no suffix
(``failure_strain``, ``poisson_ratio``). A recognised non-SI suffix (``_mpa``, ``_mm``, ``_kgf``, ``_g_cc``,
``_percent``, …) is an error whose fix says how to convert.
"""

from __future__ import annotations

SI_SUFFIXES = {
    "_n_m_per_kg": "N·m/kg",
    "_m2_per_kg": "m²/kg",
    "_m_per_n": "m/N",
    "_m_per_s": "m/s",
    "_kg_m3": "kg/m³",
    "_j_m3": "J/m³",
    "_per_s": "1/s",
    "_pa": "Pa",
    "_m2": "m²",
    "_m3": "m³",
    "_kg": "kg",
    "_m": "m",
    "_n": "N",
    "_s": "s",
    "_j": "J",
    "_c": "°C",
}
"""Name suffix -> SI unit, longest first so that ``_kg_m3`` wins over ``_m3``."""

DIMENSIONLESS_ENDINGS = ("strain", "_ratio", "_fraction", "_count", "_exponent", "cycles")
"""Names ending so are dimensionless [1]."""

NON_SI_SUFFIXES = {
    "_mpa": ("_pa", "Pa", "multiply MPa by 1e6"),
    "_gpa": ("_pa", "Pa", "multiply GPa by 1e9"),
    "_kpa": ("_pa", "Pa", "multiply kPa by 1e3"),
    "_psi": ("_pa", "Pa", "multiply psi by 6894.757"),
    "_ksi": ("_pa", "Pa", "multiply ksi by 6.894757e6"),
    "_mm": ("_m", "m", "multiply mm by 1e-3"),
    "_cm": ("_m", "m", "multiply cm by 1e-2"),
    "_um": ("_m", "m", "multiply µm by 1e-6"),
    "_nm": ("_m", "m", "multiply nm by 1e-9"),
    "_in": ("_m", "m", "multiply inches by 0.0254"),
    "_inch": ("_m", "m", "multiply inches by 0.0254"),
    "_mm2": ("_m2", "m²", "multiply mm² by 1e-6"),
    "_kgf": ("_n", "N", "multiply kg-force by 9.80665"),
    "_kn": ("_n", "N", "multiply kN by 1e3"),
    "_lb": ("_n", "N", "multiply pound-force by 4.4482216"),
    "_lbf": ("_n", "N", "multiply pound-force by 4.4482216"),
    "_lbs": ("_n", "N", "multiply pound-force by 4.4482216"),
    "_g_cc": ("_kg_m3", "kg/m³", "multiply g/cm³ by 1000"),
    "_g_cm3": ("_kg_m3", "kg/m³", "multiply g/cm³ by 1000"),
    "_m2_per_g": ("_m2_per_kg", "m²/kg", "multiply m²/g by 1000"),
    "_percent": ("", "1", "divide % by 100 and drop the suffix"),
    "_pct": ("", "1", "divide % by 100 and drop the suffix"),
    "_k": ("_c", "°C", "subtract 273.15 from kelvin"),
    "_f": ("_c", "°C", "convert °F with (F - 32) / 1.8"),
    "_min": ("_s", "s", "multiply minutes by 60"),
    "_h": ("_s", "s", "multiply hours by 3600"),
    "_days": ("_s", "s", "multiply days by 86400"),
    "_weeks": ("_s", "s", "multiply weeks by 604800"),
    "_per_min": ("_per_s", "1/s", "divide per-minute rates by 60"),
    "_mm_per_min": ("_m_per_s", "m/s", "multiply mm/min by 1/60000"),
    "_mm_per_s": ("_m_per_s", "m/s", "multiply mm/s by 1e-3"),
    "_in_per_s": ("_m_per_s", "m/s", "multiply in/s by 0.0254"),
}
"""Recognised non-SI suffix -> (SI suffix, SI unit, how to convert)."""

_FORCE_WORDS = ("load", "force")


def _longest_suffix(name: str) -> str | None:
    matches = [s for s in (*SI_SUFFIXES, *NON_SI_SUFFIXES) if name.endswith(s) and len(name) > len(s)]
    return max(matches, key=len) if matches else None


def unit_of(name: str) -> str | None:
    """SI unit of a quantity name by its suffix ('1' for dimensionless), or None if not recognised.

    The longest matching suffix decides, so ``speed_mm_per_s`` is refused rather than read as 1/s.
    """
    if name.endswith(DIMENSIONLESS_ENDINGS):
        return "1"
    suffix = _longest_suffix(name)
    if suffix is None or suffix not in SI_SUFFIXES:
        return None
    if suffix == "_kg" and any(word in name for word in _FORCE_WORDS):
        return None  # a load in kg is a kg-force, not a mass
    return SI_SUFFIXES[suffix]


def unit_problem(name: str) -> tuple[str, str] | None:
    """(problem, fix) when ``name`` does not end in an SI suffix; None when it does."""
    if unit_of(name) is not None:
        return None
    if name.endswith("_kg") and any(word in name for word in _FORCE_WORDS):
        stem = name[: -len("_kg")]
        return ("a load given in kg is a kilogram-force, not SI",
                f"write {stem}_n in newtons (kg-force × 9.80665)")
    for suffix in sorted(NON_SI_SUFFIXES, key=len, reverse=True):
        if name.endswith(suffix):
            si_suffix, unit, how = NON_SI_SUFFIXES[suffix]
            stem = name[: -len(suffix)]
            return (f"unit suffix '{suffix[1:]}' is not SI",
                    f"write {stem}{si_suffix} in {unit} ({how})")
    return ("has no recognised unit suffix",
            "end the name in an SI unit suffix (" + ", ".join(s for s in SI_SUFFIXES)
            + ") or, for a dimensionless quantity, in " + ", ".join(DIMENSIONLESS_ENDINGS))
