"""Three-point bending cost: the thesis flexure scene end to end, and the roller contacts' cost per
step against the platens' on the same beam. Prints a Markdown table; medians of repeats.

    python benchmarks/bench_flexure.py [--repeats 3] [--scene scenes/thesis_flexure.toml]
"""

from __future__ import annotations

import argparse
import statistics
import time

import warp as wp

from aerowarp.api import prepare, simulate
from aerowarp.scene import load_scene
from aerowarp.structure.dlca import generate_dlca

wp.config.quiet = True


def step_rate(scene, structure, steps: int) -> float:
    """particle-steps/s of ``steps`` steps of the scene's solver, after a 200-step warm-up."""
    model, _, solver = prepare(scene, structure, "cpu")
    solver.run(200)
    start = time.perf_counter()
    solver.run(steps)
    return model.n * steps / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scene", default="scenes/thesis_flexure.toml")
    parser.add_argument("--steps", type=int, default=3000, help="steps of the per-step comparison")
    args = parser.parse_args()
    wp.init()
    scene = load_scene(args.scene)
    structure = generate_dlca(scene.structure, "cpu")
    runs = [simulate(scene, structure).summary for _ in range(args.repeats)]
    seconds = [s["seconds"] for s in runs]
    s = runs[-1]
    platens = scene.with_overrides({"protocol.kind": "compression"})
    rollers = [step_rate(scene, structure, args.steps) for _ in range(args.repeats)]
    plates = [step_rate(platens, structure, args.steps) for _ in range(args.repeats)]
    print("| what | median | repeats |\n|---|---|---|")
    print(f"| {args.scene}: {s['n']} balls, {s['steps']} steps to {100 * scene.get('protocol').target_strain:g} % "
          f"bending strain [s] | {statistics.median(seconds):.1f} | {', '.join(f'{t:.1f}' for t in seconds)} |")
    print(f"| particle-steps/s, rollers | {statistics.median(rollers):.3g} | {', '.join(f'{r:.3g}' for r in rollers)} |")
    print(f"| particle-steps/s, platens on the same beam | {statistics.median(plates):.3g} | "
          f"{', '.join(f'{r:.3g}' for r in plates)} |")
    print(f"| rollers / platens cost per step | {statistics.median(plates) / statistics.median(rollers):.2f} | |")


if __name__ == "__main__":
    main()
