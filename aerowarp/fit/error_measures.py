"""The error tables of compare, diagnose and add-effect: relative RMS error and chi^2 per test, regime and observable,
and the headline error with and without the part the noise explains."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from .residuals import Block


def is_observable_curve(block: Block) -> bool:
    """A curve of an observable beside the stress (lateral strain, broken-bond fraction)."""
    return block.kind == "curve" and block.quantity != "stress_pa"


ERROR_TABLES = (("test", "tests"), ("regime", "regimes"), ("feature", "features"), ("observable", "observables"))
"""(row title, key of :func:`regime_errors`) of the error tables, in print order."""


def regime_errors(blocks: Sequence[Block], residuals: Sequence[np.ndarray]) -> dict:
    """Per test, per regime of the stress curves and per feature: relative RMS error [1] (RMS residual / block
    scale), chi^2 per point and excess chi^2 (sum of (r/sigma)^2 - 1), from the unwhitened residuals; a test's
    error covers its stress curve and features. The observable curves get the same measures per quantity
    ("observables") instead, so the headline error stays a stress error and is comparable with or without them."""
    tables: dict[str, dict] = {key: {} for _, key in ERROR_TABLES}

    def add(entry: dict, rel: np.ndarray, normalized: np.ndarray, test_id: str | None = None) -> None:
        entry["sum_rel2"] += float(np.sum(rel ** 2))
        entry["n"] += int(rel.size)
        entry["chi2"] += float(np.sum(normalized ** 2))
        if test_id is not None:
            entry.setdefault("tests", set()).add(test_id)

    def empty() -> dict:
        return {"sum_rel2": 0.0, "n": 0, "chi2": 0.0}

    for block, r in zip(blocks, residuals):
        r = np.asarray(r, float)
        normalized = r / block.sigma
        rel = r / block.scale if block.scale > 0 else r
        if is_observable_curve(block):
            add(tables["observables"].setdefault(block.quantity, empty()), rel, normalized, block.test_id)
            continue
        add(tables["tests"].setdefault(block.test_id, empty()), rel, normalized)
        if block.kind == "feature":
            add(tables["features"].setdefault(block.quantity, empty()), rel, normalized, block.test_id)
            continue
        for label in np.unique(block.labels):
            mask = block.labels == label
            add(tables["regimes"].setdefault(str(label), empty()), rel[mask], normalized[mask], block.test_id)

    def finish(entry):
        n = max(entry["n"], 1)
        out = {"relative_rms": math.sqrt(entry["sum_rel2"] / n), "chi2_per_point": entry["chi2"] / n,
               "excess_chi2": entry["chi2"] - entry["n"], "points": entry["n"]}
        if "tests" in entry:
            out["tests"] = sorted(entry["tests"])
        return out

    return {key: {name: finish(entry) for name, entry in entries.items()} for key, entries in tables.items()}


def _headline_rms(errors: dict, observables: bool) -> dict:
    """{(table, name): relative RMS error [1]} of the tests in :func:`regime_errors`'s ``errors``, and with
    ``observables`` of each observable curve: the entries the headline error averages."""
    keys = ("tests", "observables") if observables else ("tests",)
    return {(key, name): entry["relative_rms"] for key in keys for name, entry in errors[key].items()}


def overall_error(blocks: Sequence[Block], residuals: Sequence[np.ndarray], observables: bool = False) -> float:
    """The headline error [1]: the mean over tests of each test's relative RMS error (stress curves and features);
    with ``observables``, the mean over those and each observable curve's (lateral strain, broken bonds, ...)."""
    values = list(_headline_rms(regime_errors(blocks, residuals), observables).values())
    return float(np.mean(values)) if values else 0.0


def systematic_error(blocks: Sequence[Block], residuals: Sequence[np.ndarray], noise_rms: Sequence[np.ndarray],
                     observables: bool = False) -> float:
    """The headline error [1] beyond the noise: per test, sqrt(max(<r^2> - <n^2>, 0)) relative to the scale, with n
    the RMS [unit] a residual of pure noise has at each point (data and model scatter), averaged like
    :func:`overall_error`. Noise adds in quadrature to a systematic misfit, so this is the part of the error a better
    model can remove; it is 0 where the error is within the noise."""
    error = _headline_rms(regime_errors(blocks, residuals), observables)
    noise = _headline_rms(regime_errors(blocks, noise_rms), observables)
    values = [math.sqrt(max(error[key] ** 2 - noise[key] ** 2, 0.0)) for key in error]
    return float(np.mean(values)) if values else 0.0
