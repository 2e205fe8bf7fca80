"""The thesis's figures from result folders (matplotlib, PNG; SVG as well with ``svg=True``).

Every function takes result folders (or :class:`aerowarp.result.Result` objects already read) so that
the calibration and the diagnosis draw their figures from results written yesterday:

- :func:`stress_strain_figure`: model against measurement (thesis Fig. 26);
- :func:`calibration_figure`: a feature against a micro-parameter across runs (Figs 24, 25);
- :func:`sensitivity_figure`: curves of a one-at-a-time sweep, overlaid (Figs 29-33);
- :func:`bond_breaks_figure`: cumulative bond breaks and detachments against strain, with the stress.

Curves use ``curve.csv``'s ``strain`` [1] and ``stress_pa`` [Pa] (drawn in MPa); events use
``events.csv``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..errors import InputError
from ..outputs import atomic_file
from ..result import Result, read_result
from . import colors

PA_PER_MPA = 1e6


def as_result(result) -> Result:
    """A :class:`Result`, reading a folder where a path is given."""
    return result if isinstance(result, Result) else read_result(Path(result))


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, out: Path, overwrite: bool, svg: bool) -> Path:
    out = Path(out)
    if out.suffix.lower() != ".png":
        raise InputError(str(out), None, "figure name does not end in .png", "name the figure FILE.png (SVG is added with svg=True)")
    with atomic_file(out, overwrite) as tmp:
        fig.savefig(tmp, dpi=150, bbox_inches="tight", format="png")
    if svg:
        with atomic_file(out.with_suffix(".svg"), overwrite) as tmp:
            fig.savefig(tmp, bbox_inches="tight", format="svg")
    _pyplot().close(fig)
    return out


def _curve(result: Result) -> tuple[np.ndarray, np.ndarray]:
    for column in ("strain", "stress_pa"):
        if column not in result.curve:
            raise InputError("curve.csv", column, "column is missing", "give a result folder written by 'aerowarp run'")
    return np.asarray(result.curve["strain"], float), np.asarray(result.curve["stress_pa"], float)


def stress_at(result, strain: float) -> float:
    """Stress [Pa] at nominal ``strain`` [1], interpolated linearly in the curve (thesis Fig. 25:
    "strength at 77 % strain")."""
    eps, sigma = _curve(as_result(result))
    if len(eps) == 0 or not eps.min() <= strain <= eps.max():
        raise InputError("curve.csv", "strain", f"the curve does not reach strain {strain:g}",
                         "choose a strain inside the run's range")
    order = np.argsort(eps, kind="stable")
    return float(np.interp(strain, eps[order], sigma[order]))


def feature_value(result, feature: str) -> float:
    """A scalar of a result: a ``summary.json`` key (``modulus_pa``, ``strength_pa``, ...) or
    ``stress_at_<percent>`` (e.g. ``stress_at_77``) [Pa] read from the curve."""
    result = as_result(result)
    if feature.startswith("stress_at_"):
        return stress_at(result, float(feature.removeprefix("stress_at_")) / 100.0)
    value = result.summary.get(feature)
    if not isinstance(value, (int, float)):
        raise InputError("summary.json", feature, "is not a number in the result's summary",
                         f"use one of: {', '.join(k for k, v in result.summary.items() if isinstance(v, (int, float)))}")
    return float(value)


def stress_strain_figure(results: Sequence, out: Path, labels: Sequence[str] | None = None,
                         measured: Mapping[str, tuple[Sequence[float], Sequence[float]]] | None = None,
                         title: str = "Stress-strain: model against measurement", overwrite: bool = False,
                         svg: bool = False) -> Path:
    """Simulated curves (solid) against measured ones (``measured``: label -> (strain [1], stress [Pa]),
    dashed, black): thesis Fig. 26."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    results = [as_result(r) for r in results]
    labels = list(labels) if labels is not None else [str(r.summary.get("scene", f"model {k + 1}")) for k, r in enumerate(results)]
    for result, label in zip(results, labels):
        eps, sigma = _curve(result)
        ax.plot(eps, sigma / PA_PER_MPA, lw=1.8, label=f"simulation: {label}")
    for k, (label, (eps, sigma)) in enumerate((measured or {}).items()):
        ax.plot(np.asarray(eps, float), np.asarray(sigma, float) / PA_PER_MPA, ls="--", lw=1.6, color="black",
                alpha=1.0 - 0.25 * (k % 3), label=f"experiment: {label}")
    ax.set(xlabel="strain [1]", ylabel="stress [MPa]", title=title, xlim=(0, None), ylim=(0, None))
    ax.grid(alpha=0.3)
    ax.legend(frameon=False)
    return _save(fig, out, overwrite, svg)


def calibration_figure(results: Sequence, parameter_values: Sequence[float], out: Path, feature: str = "modulus_pa",
                       parameter_label: str = "particle normal stiffness k_n [N/m]", overwrite: bool = False,
                       svg: bool = False, target: float | None = None) -> Path:
    """A feature (``feature_value``) against a micro-parameter, one point per run, with a least-squares
    line (thesis Figs 24, 25: modulus, and stress at 77 % strain, against k_n). ``target`` [Pa], where
    given, is the measured value drawn as a horizontal line."""
    x = np.asarray(parameter_values, float)
    y = np.array([feature_value(r, feature) for r in results]) / PA_PER_MPA
    if len(x) != len(y):
        raise InputError("calibration", "parameter_values", f"{len(x)} values for {len(y)} results", "give one value per result")
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 4.4))
    order = np.argsort(x)
    ax.plot(x[order], y[order], "o", color="tab:blue", label="simulation")
    if len(x) >= 2 and np.ptp(x) > 0:
        slope, intercept = np.polyfit(x, y, 1)
        ax.plot(x[order], slope * x[order] + intercept, "-", color="tab:blue", alpha=0.6,
                label=f"linear fit: {slope:.3g} MPa per unit")
    if target is not None:
        ax.axhline(target / PA_PER_MPA, color="black", ls="--", label=f"measured: {target / PA_PER_MPA:.4g} MPa")
    name = feature.replace("_pa", "").replace("_", " ")
    ax.set(xlabel=parameter_label, ylabel=f"{name} [MPa]", title=f"Calibration: {name}")
    ax.grid(alpha=0.3)
    ax.legend(frameon=False)
    return _save(fig, out, overwrite, svg)


def sensitivity_figure(results: Sequence, labels: Sequence[str], out: Path, title: str = "Sensitivity",
                       measured: Mapping[str, tuple[Sequence[float], Sequence[float]]] | None = None,
                       overwrite: bool = False, svg: bool = False) -> Path:
    """Stress-strain curves of a one-at-a-time sweep overlaid, one label per run, e.g.
    ``"k_n = 140 N/m"`` (thesis Figs 29-33), on a sequential colour map."""
    plt = _pyplot()
    from matplotlib import colormaps

    results = [as_result(r) for r in results]
    if len(labels) != len(results):
        raise InputError("sensitivity", "labels", f"{len(labels)} labels for {len(results)} results", "give one label per result")
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    cmap = colormaps["viridis"]
    for k, (result, label) in enumerate(zip(results, labels)):
        eps, sigma = _curve(result)
        ax.plot(eps, sigma / PA_PER_MPA, lw=1.6, color=cmap(k / max(1, len(results) - 1)), label=label)
    for label, (eps, sigma) in (measured or {}).items():
        ax.plot(np.asarray(eps, float), np.asarray(sigma, float) / PA_PER_MPA, "k--", lw=1.4, label=f"experiment: {label}")
    ax.set(xlabel="strain [1]", ylabel="stress [MPa]", title=title, xlim=(0, None), ylim=(0, None))
    ax.grid(alpha=0.3)
    ax.legend(frameon=False)
    return _save(fig, out, overwrite, svg)


def event_strains(result, kind: str) -> np.ndarray:
    """Sorted strains [1] of the events of ``kind`` (``bond_break`` or ``detachment``) in events.csv."""
    return np.sort(np.array([float(e["strain"]) for e in as_result(result).events if e.get("kind") == kind], float))


def bond_breaks_figure(result, out: Path, overwrite: bool = False, svg: bool = False) -> Path:
    """Cumulative broken bonds (by mode) and detachments against strain, with the stress-strain curve
    on the right axis: where the bonds go, and what it does to the curve (thesis §6.3, Fig. 27)."""
    result = as_result(result)
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    for mode in ("tension", "shear"):
        eps = np.sort([float(e["strain"]) for e in result.events if e.get("kind") == "bond_break" and e.get("mode") == mode])
        if len(eps):
            ax.step(eps, np.arange(1, len(eps) + 1), where="post", color=np.array(colors.MODE_RGB[mode]) / 255,
                    label=f"broken bonds, {mode} ({len(eps)})")
    detached = event_strains(result, "detachment")
    if len(detached):
        ax.step(detached, np.arange(1, len(detached) + 1), where="post", color=np.array(colors.DETACHMENT_RGB) / 255,
                label=f"detachments ({len(detached)})")
    ax.set(xlabel="strain [1]", ylabel="cumulative count", title="Bond breaks and detachments", xlim=(0, None))
    ax.grid(alpha=0.3)
    right = ax.twinx()
    eps, sigma = _curve(result)
    right.plot(eps, sigma / PA_PER_MPA, color="0.35", lw=1.2, label="stress")
    right.set_ylabel("stress [MPa]")
    handles = ax.get_legend_handles_labels()[0] + right.get_legend_handles_labels()[0]
    ax.legend(handles, [h.get_label() for h in handles], frameon=False, loc="upper left")
    return _save(fig, out, overwrite, svg)
