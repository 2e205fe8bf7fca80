"""Figures of sweeps and calibrations (matplotlib, Agg): stress-strain overlays like thesis Figs 29-33,
feature-against-parameter curves like Figs 24-25, and log-log scaling plots.

Stresses are plotted in MPa and strains in %, as in the thesis; the data files keep SI units.
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import numpy as np


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def overlay_figure(curves: Sequence[tuple[str, Sequence[tuple[np.ndarray, np.ndarray]]]], path: Path,
                   title: str = "", reference: tuple[str, np.ndarray, np.ndarray] | None = None) -> None:
    """Stress [Pa] against strain [1], one colour per label; each label may carry several seeds'
    curves (drawn thin, their mean on a common strain grid drawn thick). ``reference``: a measured
    curve (label, strain, stress) drawn in black."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.6))
    colors = plt.cm.viridis(np.linspace(0.0, 0.9, max(len(curves), 1)))
    for color, (label, members) in zip(colors, curves):
        members = [(np.asarray(e, float), np.asarray(s, float)) for e, s in members if len(e) > 1]
        if not members:
            continue
        if len(members) == 1:
            strain, stress = members[0]
            ax.plot(100 * strain, stress / 1e6, color=color, label=label, lw=1.6)
            continue
        top = min(float(e.max()) for e, _ in members)
        grid = np.linspace(0.0, top, 200)
        for strain, stress in members:
            ax.plot(100 * strain, stress / 1e6, color=color, lw=0.5, alpha=0.45)
        mean = np.mean([np.interp(grid, e, s) for e, s in members], axis=0)
        ax.plot(100 * grid, mean / 1e6, color=color, lw=1.8, label=f"{label} (mean of {len(members)})")
    if reference is not None:
        label, strain, stress = reference
        ax.plot(100 * np.asarray(strain), np.asarray(stress) / 1e6, color="black", lw=1.4, ls="--", label=label)
    ax.set_xlabel("strain [%]")
    ax.set_ylabel("stress [MPa]")
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def panels_figure(x: np.ndarray, panels: Sequence[dict], path: Path, xlabel: str, title: str = "",
                  loglog: bool = False) -> None:
    """Features [Pa] against one parameter, one panel each (thesis Figs 24, 25; scaling plots).

    Each panel is a dict with ``ylabel``, ``mean`` [Pa], optional ``std`` [Pa] (the seed-to-seed
    spread, drawn as error bars), ``target`` [Pa] (the measured value, a dashed line) and ``fit``
    (exponent, prefactor) of a power law to draw. ``loglog``: logarithmic axes.
    """
    plt = _pyplot()
    x = np.asarray(x, float)
    order = np.argsort(x)
    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.2), squeeze=False)
    for ax, panel in zip(axes[0], panels):
        mean = np.asarray(panel["mean"], float)[order]
        std = np.nan_to_num(np.asarray(panel.get("std", np.zeros_like(x)), float)[order])
        ax.errorbar(x[order], mean / 1e6, yerr=std / 1e6, marker="o", capsize=3, label="aerowarp")
        if panel.get("target") is not None:
            ax.axhline(panel["target"] / 1e6, color="black", ls="--", lw=1.0, label="measured")
        if panel.get("fit") is not None:
            exponent, prefactor = panel["fit"]
            grid = np.geomspace(x.min(), x.max(), 50)
            ax.plot(grid, prefactor * grid ** exponent / 1e6, color="C3", lw=1.0,
                    label=f"power law, exponent {exponent:.2f}")
        if loglog:
            ax.set_xscale("log")
            ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(panel["ylabel"].replace("[Pa]", "[MPa]"))
        ax.set_title(panel.get("title", ""), fontsize=9)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
