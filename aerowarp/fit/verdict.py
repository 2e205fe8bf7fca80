"""The diagnosis's verdict from its ranked candidates and residual segments (aerowarp.fit.diagnose, steps 5 and 7):
ambiguity groups and the tests that separate them, the verdict itself, and the notes it carries (what the design
cannot resolve and which test would, an effect the first-order model cannot size, an inertial loading)."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from scipy import stats

from ..protocols.quasi_static import QUASI_STATIC_LIMIT


def drop_difference_sd(t_a: float, t_b: float, cosine: float) -> float:
    """Standard deviation [1] of the difference t_a^2 - t_b^2 of two candidates' t^2 drops under the noise: to first
    order d(t_a^2 - t_b^2) = 2 t_a dt_a - 2 t_b dt_b, each dt of unit variance, correlated by the cosine of the two
    projected signatures."""
    return 2.0 * math.sqrt(max(t_a ** 2 + t_b ** 2 - 2.0 * t_a * t_b * cosine, 0.0))


def ambiguity_groups(rows: list[dict], ambiguity_chi2: float, designs_present: Sequence[str] = (),
                     survives=None) -> list[dict]:
    """Groups of significant candidates whose chi^2 drops lie within ``ambiguity_chi2`` of the group's best, or within
    two standard deviations of the drops' difference (:func:`drop_difference_sd`: with strong signals a fixed margin
    would separate candidates the noise cannot), and which this data cannot tell apart: their projected signatures
    point the same way (|cos| > 0.5), or neither stays significant once the other is fitted (``survives(row,
    fitted)``: whether ``row`` does; None: the cosine alone), with the extra test separating
    each pair. Two signatures at an angle that explain the same residual equally well are as ambiguous as two
    parallel ones: the joint fit cannot prefer either."""
    groups, used = [], set()
    significant = [row for row in rows if row["significant"]]

    def indistinguishable(lead, other, cos) -> str | None:
        if abs(cos) > 0.5:
            return "same direction"
        if survives is not None and not survives(other, lead) and not survives(lead, other):
            return "neither significant once the other is fitted"
        return None

    for lead in significant:
        if lead["effect"] in used:
            continue
        members, separations = [lead], []
        for other in significant:
            if other is lead or other["effect"] in used:
                continue
            cos = _cosine(lead["_ps"], other["_ps"])
            margin = max(ambiguity_chi2, 2.0 * drop_difference_sd(lead["t"], other["t"], cos))
            why = indistinguishable(lead, other, cos) if lead["chi2_drop"] - other["chi2_drop"] < margin else None
            if why is not None:
                members.append(other)
                separations.append({"effects": [lead["effect"], other["effect"]], "cosine": cos, "why": why,
                                    "separating_tests": separating_tests(lead["shows_in"], other["shows_in"], designs_present)})
        used.update(m["effect"] for m in members)
        groups.append({"effects": [m["effect"] for m in members], "separations": separations})
    return groups


def separating_tests(shows_a: Sequence[str], shows_b: Sequence[str], designs_present: Sequence[str] = ()) -> list[str]:
    """Test designs in which exactly one of two effects shows, those the dataset lacks first."""
    from ..effects.base import TEST_DESIGNS
    differ = sorted(set(shows_a) ^ set(shows_b), key=lambda d: (d in designs_present, d))
    return [f"{d}: {TEST_DESIGNS.get(d, d)}" for d in differ] or ["no declared test design separates them: measure an observable beyond stress"]


def _cosine(a: np.ndarray, b: np.ndarray) -> float:
    na, nb = float(np.linalg.norm(a)), float(np.linalg.norm(b))
    return float(a @ b / (na * nb)) if na > 0 and nb > 0 else 0.0


def _where(segment: dict) -> str:
    """A residual segment in words: a regime of a curve, or a feature (its label "feature:NAME")."""
    if segment["regime"].startswith("feature:"):
        return f"feature {segment['regime'].removeprefix('feature:')} ({segment['test']}, t = {segment['t']:.1f})"
    return f"regime {segment['regime']} ({segment['test']}, {segment['shape']}, t = {segment['t']:.1f})"


def _named(effect: str, group: Sequence[str]) -> str:
    """An effect verdict in words, with the rest of its ambiguity group."""
    others = [e for e in group if e != effect]
    return f"missing effect: {effect}" + (f" (ambiguous with {', '.join(others)}: see the separating tests)" if others else "")


def decide(rows, groups, segments_base, segments_after, alpha, designs_present: Sequence[str] = ()) -> dict:
    """The verdict (see the module docstring, step 7)."""
    best = rows[0] if rows else None
    if best is not None and best["significant"]:
        left = segments_after[0] if segments_after else None
        group = next((g["effects"] for g in groups if best["effect"] in g["effects"]), [best["effect"]])
        if left is not None and left["p_corrected"] < alpha:
            return {"kind": "unexplained", "regime": left["regime"], "test": left["test"], "quantity": left["quantity"],
                    "effect": None,
                    "partial_candidate": best["effect"], "ambiguity_group": group, "p_residual_after": left["p_corrected"],
                    "residual_segment": left,
                    "text": f"unexplained residual in {_where(left)}: it stays significant after the best candidate, "
                            f"{best['effect']}, is added"}
        return {"kind": "effect", "effect": best["effect"], "regime": None, "ambiguity_group": group,
                "text": _named(best["effect"], group),
                "p_residual_after": left["p_corrected"] if left else 1.0}
    worst = segments_base[0] if segments_base else None
    if worst is not None and worst["p_corrected"] < alpha:
        return {"kind": "unexplained", "regime": worst["regime"], "test": worst["test"], "quantity": worst["quantity"],
                "effect": None, "partial_candidate": None, "residual_segment": worst,
                "text": f"unexplained residual in {_where(worst)}: no candidate explains it"}
    unresolved = [row for row in rows if not row["resolvable"]]
    missing = missing_designs(unresolved, designs_present)
    text = "no significant missing effect"
    too_small = [row for row in rows if row.get("below_first_order_floor")]
    if too_small:
        text += "; " + ", ".join(f"{row['effect']} matches the residual only at {row['coefficient']:.2g} probe strengths"
                                 for row in too_small) + f", below the first-order floor ({FIRST_ORDER_FLOOR:g}): not named"
    if unresolved:
        text += (f"; this design cannot resolve {', '.join(row['effect'] for row in unresolved)} (signatures within the "
                 f"model's own seed scatter){unresolvable_advice(missing)}")
    return {"kind": "none", "effect": None, "regime": None, "text": text,
            "not_resolvable": [row["effect"] for row in unresolved], "missing_designs": missing,
            "below_first_order_floor": [row["effect"] for row in too_small]}


def missing_designs(rows: Sequence[dict], designs_present: Sequence[str]) -> dict[str, list[str]]:
    """{candidate: the test designs it shows in (its ``shows_in``) that the dataset lacks} for the ``rows`` that
    declare any."""
    return {row["effect"]: [d for d in row["shows_in"] if d not in designs_present] for row in rows if row["shows_in"]}


def unresolvable_advice(missing: dict[str, list[str]]) -> str:
    """The verdict's advice on the candidates it cannot resolve (``missing``: :func:`missing_designs`): the tests
    (keys of aerowarp.effects.TEST_DESIGNS) they would show in that the dataset lacks, or, where it has them
    all, that only more specimens or a model whose stress they move would help."""
    parts = [f"{name} would show in {' or '.join(designs)}, which this dataset lacks"
             for name, designs in missing.items() if designs]
    covered = [name for name, designs in missing.items() if not designs]
    if covered:
        verb = "shows" if len(covered) == 1 else "show"
        parts.append(f"{', '.join(covered)} {verb} in tests it has: more model seeds and replicates, or a model whose "
                     "stress they move, would be needed")
    return "; " + "; ".join(parts or ["more model seeds and replicates would be needed"])


FIRST_ORDER_REACH = 4.0
"""Largest coefficient [probe strengths] the first-order prediction is trusted at (add-effect's scan reaches 4x)."""
FIRST_ORDER_FLOOR = 0.25
"""Smallest coefficient [probe strengths] a candidate is named at (add-effect's scan starts at 0.25x): the signature is
the secant from null to the probe, and a threshold effect (bond yield) at a few per cent of it does not follow it."""


def sizing_note(verdict: dict, rows: Sequence[dict]) -> str:
    """What to add to a verdict whose named (or partial) candidate the first-order model cannot size: its
    coefficient beyond :data:`FIRST_ORDER_REACH` probe strengths, or a predicted error (over tests and observables,
    where the rows carry it) that rises; "" otherwise."""
    name = verdict.get("effect") or verdict.get("partial_candidate")
    row = next((r for r in rows if r["effect"] == name), None)
    if row is None:
        return ""
    before = row.get("expected_error_all_before", row["expected_error_before"])
    after = row.get("expected_error_all_after", row["expected_error_after"])
    if abs(row["coefficient"]) <= FIRST_ORDER_REACH and after <= before:
        return ""
    return (f"; its size is beyond the first-order prediction ({row['coefficient']:.2g} probe strengths, expected error "
            f"{before:.3g} -> {after:.3g}): the model is far from the data, calibrate the base parameters first "
            f"(aerowarp calibrate), then fit {name} with add-effect")


def encompassing_note(verdict: dict, rows: Sequence[dict]) -> str:
    """What to add to a verdict whose named (or partial) candidate was moved first because it explains what the
    candidate ranked first alone does and more (``given`` on the rows, aerowarp.fit.diagnose.encompassing_first);
    "" otherwise."""
    name = verdict.get("effect") or verdict.get("partial_candidate")
    row = next((r for r in rows if r["effect"] == name), None)
    if row is None or "encompasses" not in row:
        return ""
    other = next(r for r in rows if r["effect"] == row["encompasses"])
    return (f"; {other['effect']} ranks first alone (t = {other['t']:.1f}) but adds nothing once {name} is fitted "
            f"(t = {other['given']['t']:.1f}, p = {other['given']['p']:.2g}), while {name} stays significant after it "
            f"(t = {row['given']['t']:.1f}, p = {row['given']['p']:.2g})")


def complete_note(verdict: dict, rows: Sequence[dict]) -> str:
    """What to add to a verdict whose named candidate was moved first because, unlike the candidate ranked first, it
    leaves no significant residual segment (``complete_over`` on its row, aerowarp.fit.diagnose.complete_first);
    "" otherwise."""
    row = next((r for r in rows if r["effect"] == verdict.get("effect")), None)
    if row is None or "complete_over" not in row:
        return ""
    over = row["complete_over"]
    return (f"; {over['effect']} ranks first (t = {over['t']:.1f}) but leaves a residual in {_where(over['segment'])}, "
            f"and {row['effect']} (t = {row['t']:.1f}) leaves none")


def segment_fit(residual: np.ndarray, signature: np.ndarray, bounds: tuple[float, float],
                reach: float = FIRST_ORDER_REACH) -> dict[str, float]:
    """How far a candidate reaches on one residual segment: its best coefficient (within ``bounds`` and at most
    ``reach`` probe strengths), the fraction [1] of the residual's sum of squares that removes, and the size of its
    change at the probe strength over the residual's (``probe_ratio`` [1])."""
    norm, total = float(signature @ signature), float(residual @ residual)
    if norm == 0.0 or total == 0.0:
        return {"coefficient": 0.0, "explained_fraction": 0.0, "probe_ratio": 0.0}
    a = float(np.clip(signature @ residual / norm, max(bounds[0], -reach), min(bounds[1], reach)))
    return {"coefficient": a, "explained_fraction": 1.0 - float(np.sum((residual - a * signature) ** 2)) / total,
            "probe_ratio": float(np.sqrt(norm / total))}


def reach_note(verdict: dict, fits: dict[str, dict[str, float]]) -> str:
    """What to add to an "unexplained residual" verdict: whether any candidate could explain the failing segment
    within the first-order reach (``fits``: {candidate: :func:`segment_fit`}), and, for the candidate it was left
    after, what more of it leaves there (the verdict's ``leftover_after_more``); "" for other verdicts."""
    if verdict.get("kind") != "unexplained" or not fits:
        return ""
    best = max(fits, key=lambda name: fits[name]["explained_fraction"])
    if fits[best]["explained_fraction"] >= 0.5:
        left = verdict.get("leftover_after_more") if best == verdict.get("partial_candidate") else None
        return (f"; {best} would explain {fits[best]['explained_fraction']:.0%} of it at {fits[best]['coefficient']:.2g} "
                "probe strengths, but not together with the rest of the data"
                + (f" (more of it there leaves t = {left['t']:.1f})" if left is not None else ""))
    largest = max(fits, key=lambda name: fits[name]["probe_ratio"])
    return (f"; no candidate explains half of it within {FIRST_ORDER_REACH:g} probe strengths (at its probe strength "
            f"the largest, {largest}, moves it by {fits[largest]['probe_ratio']:.1%} of the residual): the missing "
            f"mechanism acts on {verdict.get('quantity', 'this quantity')} there")


SAME_EFFECT_FRACTION = 0.8
"""Fraction [1] of the segment left after the best candidate that the candidate alone must explain there
(:func:`segment_fit`) for :func:`same_effect_leftover` to read the leftover as more of the same effect."""
SAME_EFFECT_SIZE_RATIO = 2.0
"""Largest ratio [1] between the candidate's size on the leftover segment and over all the data for that reading."""


def leftover_after_more(segment: dict, leftover_fit: dict[str, float], alpha: float) -> dict:
    """What the failing ``segment`` (its row of residual segments: t, dof, p, p_corrected) keeps once more of the
    candidate it was left after explains ``leftover_fit``'s share of it (:func:`segment_fit` on that leftover): its
    t scaled by sqrt(1 - share), as if the t followed the leftover's root-mean-square (exact for a leftover of the
    segment's own shape), the p-value corrected by the segment's multiplicity, and whether that is still significant
    at ``alpha``: a large share of a large residual can leave a significant leftover of another shape."""
    share = min(max(leftover_fit["explained_fraction"], 0.0), 1.0)
    t = float(segment["t"]) * math.sqrt(1.0 - share)
    law = stats.norm if not math.isfinite(segment["dof"]) else stats.t(max(segment["dof"], 1.0))
    multiplicity = segment["p_corrected"] / segment["p"] if segment["p"] > 0.0 else 1.0
    p_corrected = min(1.0, float(2.0 * law.sf(abs(t))) * multiplicity)
    return {**leftover_fit, "t": t, "p_corrected": p_corrected, "significant": p_corrected < alpha}


def same_effect_leftover(verdict: dict, fits: dict[str, dict[str, float]], row: dict, leftover: dict | None) -> dict:
    """The verdict once more, where an "unexplained residual" is more of the candidate ``row`` (its report row: the
    best candidate the residual was left after, or, where none was significant, the top-ranked one): no other
    candidate explains the failing segment better, it explains :data:`SAME_EFFECT_FRACTION` of it, at a size within
    :data:`SAME_EFFECT_SIZE_RATIO` of its coefficient [probe strengths] over all the data, and, where the residual was
    left after it, more of it leaves no significant residual there (``leftover``: :func:`leftover_after_more`; None:
    not measured). The effect is then named:
    the first-order model sized it a little off in one segment (a cryogenic stiffening whose plateau, where the noise
    is small, asks for slightly more of it than the rest of the data), or the segment holds most of a weak effect's
    evidence (a densification stiffening whose trace is one cubic term of a broken-bond curve), and add-effect's fit
    of the simulated effect settles it; anything else is returned unchanged."""
    name, coefficient = row["effect"], float(row["coefficient"])
    if verdict.get("kind") != "unexplained" or not fits or coefficient == 0.0:
        return verdict
    best = max(fits, key=lambda candidate: fits[candidate]["explained_fraction"])
    fit = fits[best]
    size_ratio = fit["coefficient"] / coefficient
    left_after = verdict.get("partial_candidate") == name and leftover is not None
    if (best != name or fit["explained_fraction"] < SAME_EFFECT_FRACTION
            or not 1.0 / SAME_EFFECT_SIZE_RATIO <= size_ratio <= SAME_EFFECT_SIZE_RATIO
            or left_after and leftover["significant"]):
        return verdict
    where = _where(verdict["residual_segment"])
    share = f"{fit['explained_fraction']:.0%}"
    sizes = f"at {fit['coefficient']:.2g} probe strengths against {coefficient:.2g} over all the data"
    if verdict.get("partial_candidate") == name:
        text = (f"{_named(name, verdict['ambiguity_group'])}; it leaves a residual in {where}, which {name} alone "
                f"explains {share} of {sizes}")
        if left_after:
            text += f" (more of it there leaves t = {leftover['t']:.1f})"
    else:
        text = (f"missing effect: {name}; over all the data it is not significant (corrected p "
                f"{row['p_value_corrected']:.2g}), but the residual in {where} is, and {name} alone explains {share} of "
                f"it {sizes}")
    return {**verdict, "kind": "effect", "effect": name, "regime": None, "partial_candidate": name,
            "ambiguity_group": verdict.get("ambiguity_group") or [name],
            "leftover_coefficient": fit["coefficient"], "leftover_explained_fraction": fit["explained_fraction"],
            "text": text + ": add it and diagnose again"}


def verdict_on_fitted_model(verdict: dict, row: dict, left: dict, left_rows: Sequence[dict]) -> dict:
    """The "unexplained" ``verdict`` once more, from what the model its best candidate ``row`` fits leaves when simulated
    (step 10: ``left``, the verdict on that residual, and ``left_rows``, its candidates): the candidate is named where
    the fitted model leaves no significant residual, or only more or less of the same candidate; otherwise the
    verdict stays, and says what the fitted model leaves."""
    name = row["effect"]
    if not (left["kind"] == "none" or left["kind"] == "effect" and left["effect"] == name):
        return {**verdict, "text": verdict["text"] + f"; the fitted model, simulated, leaves: {left['text']}"}
    if left["kind"] == "none":
        leaves = "no significant residual"
    else:
        leaves = f"only more or less of {name} (t = {next(r['t'] for r in left_rows if r['effect'] == name):.1f})"
    group = verdict.get("ambiguity_group") or [name]
    return {**verdict, "kind": "effect", "effect": name, "regime": None, "partial_candidate": name,
            "ambiguity_group": group,
            "text": (f"{_named(name, group)}: the first-order model left a residual in {_where(verdict['residual_segment'])}, "
                     f"and the fitted model ({name} at {row['coefficient']:.2g} probe strengths, the base re-tuned), "
                     f"simulated, leaves {leaves}")}


def loading_note(verdict: dict, inertial_number: float) -> str:
    """What to add to a verdict that lists unresolvable candidates when the model's median inertial number [1]
    (up to the modulus strain) says its loading is not quasi-static; "" otherwise."""
    if not verdict.get("not_resolvable") or not inertial_number >= QUASI_STATIC_LIMIT:
        return ""
    return (f"; the model's loading is not quasi-static (median inertial number {inertial_number:.2g} up to the modulus "
            f"strain, >= {QUASI_STATIC_LIMIT:g}), which hides bond and friction effects behind the momentum of the "
            "platens: a slower protocol.platen_speed_m_s may resolve them")
