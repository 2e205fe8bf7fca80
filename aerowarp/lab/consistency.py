"""The consistency report: each value recomputed from raw numbers beside the value its source states."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .statistics import relative_difference

FLAG_THRESHOLD = 0.05
"""Relative difference [1] above which a check is flagged (5 %)."""


@dataclass(frozen=True)
class Check:
    """One recomputed value against a stated one, both in SI (``unit``)."""

    where: str        # test, group or relation id
    quantity: str     # feature name (e.g. strength_pa) or relation quantity (exponent, ratio, slope)
    statistic: str    # value, mean, std, exponent, ratio, slope
    recomputed: float
    stated: float
    unit: str
    method: str       # how the recomputed value was obtained
    source: str       # where the stated value is printed
    basis: str = ""   # short label of what was recomputed from (replicates, raw numbers, a fit variant)

    @property
    def relative_difference(self) -> float:
        """(recomputed − stated) / |stated| [1]; NaN if the stated value is zero."""
        return relative_difference(self.recomputed, self.stated)

    @property
    def flagged(self) -> bool:
        """True when the relative difference exceeds :data:`FLAG_THRESHOLD` (or cannot be computed)."""
        rd = self.relative_difference
        return not math.isfinite(rd) or abs(rd) > FLAG_THRESHOLD

    @property
    def within_rounding(self) -> bool:
        """True when the recomputed value, rounded to the stated value's significant digits, equals it."""
        digits = significant_digits(self.stated)
        if digits == 0 or not math.isfinite(self.recomputed):
            return self.recomputed == self.stated
        return float(f"{self.recomputed:.{digits - 1}e}") == float(f"{self.stated:.{digits - 1}e}")

    def as_dict(self) -> dict:
        rd = self.relative_difference
        return {"where": self.where, "quantity": self.quantity, "statistic": self.statistic,
                "recomputed": self.recomputed, "stated": self.stated, "unit": self.unit,
                "relative_difference": rd if math.isfinite(rd) else None, "flagged": self.flagged,
                "within_rounding": self.within_rounding, "basis": self.basis,
                "method": self.method, "source": self.source}


def significant_digits(value: float) -> int:
    """Significant digits of ``value`` as written in its shortest form, trailing zeros dropped (0 for 0)."""
    if value == 0 or not math.isfinite(value):
        return 0
    digits = "".join(ch for ch in repr(abs(float(value))).split("e")[0] if ch.isdigit()).strip("0")
    return max(1, len(digits))


def summary(checks: list[Check]) -> dict:
    """Counts of checks and flags, and the largest relative difference."""
    finite = [abs(c.relative_difference) for c in checks if math.isfinite(c.relative_difference)]
    return {"checks": len(checks), "flagged": sum(c.flagged for c in checks),
            "threshold": FLAG_THRESHOLD, "max_abs_relative_difference": max(finite) if finite else None}
