"""How the structural mechanisms move the as-made BET surface area that the hidden-effect data measure.

Usage:  python benchmarks/as_made_surface_area.py [--scene scenes/hidden_effects_bonded.toml] [--seeds 6]

Per structure seed (the hidden-effect data's first specimen seeds, 1000 on), the specific surface area of the
DLCA structure as generated, after pruning its dead ends and closing them (prune_dead_ends and close_dead_ends at
their probe strengths), and generated with more uniform particles (the outside mechanism at its probe: the radius
spread x 0.4). Prints, per mechanism, the median paired relative change [%] over the seeds and its spread; a bond
law moves none of these (the area is measured before the test).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from aerowarp.api import scene_protocol
from aerowarp.effects.apply import apply_effects
from aerowarp.effects.base import get_effect
from aerowarp.fit.selftest import DATA_SEED_BASE, UNIFORM_PARTICLES, UNIFORM_PARTICLES_PROBE, hidden_overrides
from aerowarp.scene import load_scene
from aerowarp.structure.dlca import generate_dlca
from aerowarp.structure.surface import specific_surface_area

ROOT = Path(__file__).resolve().parents[1]


def area_changes(scene, seeds: int) -> tuple[list[float], dict[str, list[float]]]:
    """The as-made specific surface areas [m^2/kg] of ``seeds`` structures, and per mechanism their paired relative
    changes [1]."""
    skeletal = scene.get("material").skeletal_density_kg_m3
    uniform = hidden_overrides(scene, UNIFORM_PARTICLES, UNIFORM_PARTICLES_PROBE)
    structural = {name: scene.with_overrides(hidden_overrides(scene, name, get_effect(name).probe))
                  for name in ("prune_dead_ends", "close_dead_ends")}
    changes: dict[str, list[float]] = {name: [] for name in (*structural, UNIFORM_PARTICLES)}
    areas = []
    for seed in range(DATA_SEED_BASE, DATA_SEED_BASE + seeds):
        made = generate_dlca(scene.with_overrides({"structure.seed": seed}).structure)
        area = specific_surface_area(made.positions, made.radii, skeletal)
        variants = {name: apply_effects(s, s.get("material"), scene_protocol(s), made)[1] for name, s in structural.items()}
        variants[UNIFORM_PARTICLES] = generate_dlca(scene.with_overrides(uniform | {"structure.seed": seed}).structure)
        for name, structure in variants.items():
            changes[name].append(specific_surface_area(structure.positions, structure.radii, skeletal) / area - 1.0)
        areas.append(area)
    return areas, changes


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scene", type=Path, default=ROOT / "scenes" / "hidden_effects_bonded.toml")
    parser.add_argument("--seeds", type=int, default=6, help="structure seeds (default 6)")
    args = parser.parse_args()
    areas, changes = area_changes(load_scene(args.scene), args.seeds)
    print(f"as made: median {np.median(areas) / 1e3:.1f} m2/g over {args.seeds} seeds (spread {np.std(areas, ddof=1) / np.mean(areas):.1%})")
    for name, values in changes.items():
        print(f"{name:<28} median change {np.median(values):+.2%}  (seed spread {np.std(values, ddof=1):.2%})")


if __name__ == "__main__":
    main()
